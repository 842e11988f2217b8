"""Where the parts are at any time of a plan, sampled for the page and figures; the
arms' joints are ``PlanTimeline``'s (``plan_timeline.py``), as in MuJoCo and the
exports.

With arms, parts wait at their staging poses, ride on the tool while a
segment carries them (``T_world_tcp @ inv(T_part_tcp)``) and stay home after.
Without arms (``--no-arms`` plans) each part in turn flies along its finishing
path at ``NO_ARMS_SPEED_M_S`` and is hidden before its step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from furniplan.geometry.assembly import Assembly
from furniplan.output.frame import final_pose
from furniplan.plan import Plan, Segment
from furniplan.plan_timeline import PlanTimeline

if TYPE_CHECKING:  # an annotation: the terminal summary loads no kinematics kernels
    from furniplan.robot.kinematics import ArmKinematics

NO_ARMS_SPEED_M_S = 0.15
NO_ARMS_PAUSE_S = 0.5


@dataclass(frozen=True, eq=False)
class StepSpan:
    """One assembly step on the replay's clock: index, part, arm ("" without arms), seconds."""

    index: int
    part: str
    arm: str
    start_s: float
    end_s: float


def path_length_m(poses: NDArray[np.float64]) -> float:
    """Length of the polyline through the translations of (k, 4, 4) poses, metres."""
    d = np.diff(poses[:, :3, 3], axis=0)
    return float(np.linalg.norm(d, axis=1).sum())


def step_spans(plan: Plan) -> tuple[StepSpan, ...]:
    """The steps on the replay's clock: the plan's own times, or made up without arms."""
    if plan.steps:
        return tuple(StepSpan(s.index, s.part, s.arm, s.start_s, s.end_s) for s in plan.steps)
    if plan.disassembly is None:
        return ()
    spans, t = [], 0.0
    for i, name in enumerate(plan.disassembly.assembly_order):
        length = path_length_m(plan.disassembly.finishing_path(name))
        end = t + NO_ARMS_PAUSE_S + max(length / NO_ARMS_SPEED_M_S, 0.5)
        spans.append(StepSpan(i, name, "", t, end))
        t = end
    return tuple(spans)


def interpolate_poses(poses: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Poses along a path at fractions ``u`` (n,) of its length: translation linear, rotation slerp.

    poses: (k, 4, 4), k >= 2. Returns (n, 4, 4).
    """
    p = poses[:, :3, 3]
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    # A pure rotation (zero length) is spread evenly over its poses instead.
    s = s / s[-1] if s[-1] > 1e-12 else np.linspace(0.0, 1.0, len(poses))
    s = np.maximum.accumulate(s + np.arange(len(s)) * 1e-12)
    u = np.clip(u, 0.0, 1.0) * s[-1]
    out = np.tile(np.eye(4), (len(u), 1, 1))
    out[:, :3, 3] = np.stack([np.interp(u, s, p[:, k]) for k in range(3)], axis=1)
    out[:, :3, :3] = Slerp(s, Rotation.from_matrix(poses[:, :3, :3]))(u).as_matrix()
    return out


def _attached(plan: Plan) -> dict[str, list[Segment]]:
    out: dict[str, list[Segment]] = {}
    for step in plan.steps:
        for seg in step.segments:
            if seg.part is not None:
                out.setdefault(seg.part, []).append(seg)
    return out


def part_poses_at(
    plan: Plan,
    assembly: Assembly,
    kinematics: dict[str, ArmKinematics],
    times: NDArray[np.float64],
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.bool_]]]:
    """Per part, (n, 4, 4) ``T_world_part`` at ``times`` and (n,) whether it is shown.

    ``assembly`` must be in the plan's frame (``assembly_in_plan_frame``).
    """
    poses: dict[str, NDArray[np.float64]] = {}
    shown: dict[str, NDArray[np.bool_]] = {}
    for p in assembly.parts:
        poses[p.name] = np.tile(final_pose(assembly, plan, p.name), (len(times), 1, 1))
        shown[p.name] = np.ones(len(times), dtype=bool)
    if plan.steps:
        timeline = PlanTimeline(plan)
        attached = _attached(plan)
        for step in plan.steps:
            segs = sorted(attached.get(step.part, []), key=lambda s: s.start_s)
            pose = poses[step.part]
            if not segs:
                pose[times < step.start_s] = step.T_world_staged
                continue
            pose[times < segs[0].start_s] = step.T_world_staged
            T_tcp_part = np.linalg.inv(step.grasp.T_part_tcp)
            for seg in segs:
                inside = (times >= seg.start_s) & (times <= seg.end_s)
                if inside.any():
                    q = timeline.q_at(seg.arm, times[inside])
                    pose[inside] = kinematics[seg.arm].tcp(q) @ T_tcp_part
    elif plan.disassembly is not None:
        for span in step_spans(plan):
            path = plan.disassembly.finishing_path(span.part)
            t0 = span.start_s + NO_ARMS_PAUSE_S
            u = (times - t0) / max(span.end_s - t0, 1e-9)
            moving = (times >= span.start_s) & (times <= span.end_s)
            poses[span.part][moving] = interpolate_poses(path, u[moving])
            shown[span.part] = times >= span.start_s
    return poses, shown
