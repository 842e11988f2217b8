"""What the replay page draws, computed in Python: sampled poses as compact arrays.

Everything is in the plan's world frame (metres). Arrays are little-endian
float32, base64-encoded, so the page needs no kinematics of its own: part
poses as 3×4 row-major matrices per frame, each arm primitive (capsule or
cylinder) as its axis end points per frame, from forward kinematics, and each
box of an arm's tool (a gripper's palm, fingers and pads) as a 3×4 pose per
frame, its fingers as far apart as the plan has the jaws at that frame.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.output.colours import part_colours
from furniplan.output.frame import assembly_in_plan_frame, final_pose
from furniplan.output.timeline import part_poses_at, step_spans
from furniplan.output.workcell_view import ArmView, arm_views, jaw_widths
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline

FPS = 20.0
MAX_FRAMES = 6000
_ARM_COLOURS = {"A": (0.55, 0.62, 0.72), "B": (0.72, 0.66, 0.55)}
_TOOL_COLOUR = (0.2, 0.2, 0.22)


def _b64(a: NDArray[Any], dtype: str = "<f4") -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _round(v: Any) -> list[float]:
    return [round(float(x), 6) for x in np.ravel(v)]


def frame_times(duration_s: float, fps: float = FPS) -> NDArray[np.float64]:
    """(n,) sample times over [0, duration], at most ``MAX_FRAMES`` of them."""
    n = int(np.ceil(duration_s * fps)) + 1
    return np.linspace(0.0, duration_s, min(max(n, 2), MAX_FRAMES))


def replay_data(plan: Plan, assembly: Assembly, fps: float = FPS) -> dict[str, Any]:
    """The page's data (JSON-able) for ``plan`` of ``assembly``."""
    asm = assembly_in_plan_frame(assembly, plan)
    spans = step_spans(plan)
    duration = max((s.end_s for s in spans), default=0.0)
    times = frame_times(max(duration, 1e-3), fps)
    arms = arm_views(plan)
    kin = {a.name: a.kinematics for a in arms}
    poses, shown = part_poses_at(plan, asm, kin, times)
    colours = part_colours(list(plan.disassembly.assembly_order) if plan.disassembly else asm.names)
    colours.update({n: c for n, c in part_colours(asm.names).items() if n not in colours})

    parts = _part_data(plan, asm, times, poses, shown, colours)

    widths = jaw_widths(plan, times) if arms else {}
    arm_data, statics, tcp_paths = [], [], []
    for arm in arms:
        data, static, paths = _arm_data(plan, arm, times, widths)
        arm_data.append(data)
        statics.append(static)
        tcp_paths += paths

    finishing = _finishing_paths(plan)

    lo, hi = asm.bounds
    return {
        "title": plan.assembly,
        "status": plan.status,
        "reason": plan.reason,
        "times": {"fps": float((len(times) - 1) / times[-1]), "n": len(times)},
        "duration": float(times[-1]),
        "centre": _round((lo + hi) / 2),
        "size": float(np.max(hi - lo)),
        "parts": parts,
        "arms": arm_data,
        "statics": statics,
        "finishing": finishing,
        "tcp": tcp_paths,
        "staging": _staging_areas(plan, asm),
        "steps": [
            {"index": s.index, "part": s.part, "arm": s.arm, "start": s.start_s, "end": s.end_s}
            | _changes_in(plan, s.start_s, s.end_s)
            for s in spans
        ],
        "events": [
            {
                "t": e.time_s,
                "arm": e.arm,
                "kind": e.kind,
                "part": e.part,
                "text": plan.event_words(e),
            }
            for e in plan.events
        ],
    }


def _changes_in(plan: Plan, start_s: float, end_s: float) -> dict[str, Any]:
    """The tool changes of a step (its time span), as the page lists them under it:
    {"changes": ["arm A: change tool suction:30 → 2f85 (for rod)", ...]}, or {}."""
    found = [
        f"arm {e.arm}: {plan.event_words(e)}"
        for e in plan.tool_changes
        if start_s <= e.time_s <= end_s
    ]
    return {"changes": found} if found else {}


def _part_data(
    plan: Plan,
    asm: Assembly,
    times: NDArray[np.float64],
    poses: dict[str, NDArray[np.float64]],
    shown: dict[str, NDArray[np.bool_]],
    colours: dict[str, tuple[float, float, float]],
) -> list[dict[str, Any]]:
    """Per part: its colour, triangles, pose per frame, first frame shown and final position."""
    parts = []
    for p in asm.parts:
        tris = p.mesh.vertices[p.mesh.faces].reshape(-1, 3)
        visible = np.flatnonzero(shown[p.name])
        parts.append(
            {
                "name": p.name,
                "colour": _round(colours[p.name]),
                "tris": _b64(tris),
                "poses": _b64(poses[p.name][:, :3, :4].reshape(len(times), 12)),
                "shown_from": int(visible[0]) if len(visible) else len(times),
                "final": _round(final_pose(asm, plan, p.name)[:3, 3]),
            }
        )
    return parts


def _arm_data(
    plan: Plan, arm: ArmView, times: NDArray[np.float64], widths: dict[str, NDArray[np.float64]]
) -> tuple[dict[str, Any], dict[str, Any], list[dict[str, Any]]]:
    """One arm's shapes and their poses per frame, its pedestal, and its tool's path per step
    it places a part in."""
    q = PlanTimeline(plan).q_at(arm.name, times)
    T = arm.poses_at(q, widths.get(arm.name))  # (n, s, 4, 4)
    boxed = np.array([s.kind == "box" for s in arm.shapes], dtype=bool)
    half = np.array([s.half_length_m for s in arm.shapes])[None, :, None]
    T_axis, T_box = T[:, ~boxed], T[:, boxed]
    axis = T_axis[..., :3, 2] * half[:, ~boxed]
    ends = np.stack([T_axis[..., :3, 3] - axis, T_axis[..., :3, 3] + axis], axis=2)
    base = _ARM_COLOURS.get(arm.name, (0.6, 0.6, 0.6))

    def colour(name: str, base: tuple[float, ...] = base) -> list[float]:
        return _round(_TOOL_COLOUR if name.startswith("tool") else base)

    # Which tool each shape belongs to (-1: the arm's own), and each frame's tool: a
    # plan with tool changes shows only the tool on the arm then.
    owner = np.full(len(arm.shapes), -1)
    if arm.changes:
        for k, (_, _, idx) in enumerate(arm.tool_slices):
            owner[idx] = k
    data: dict[str, Any] = {
        "name": arm.name,
        "tool": {"name": arm.tool.name, "kind": arm.tool.kind, "label": arm.tool.label},
        "shapes": [
            {
                "name": s.name,
                "kind": s.kind,
                "radius": round(s.radius_m, 5),
                "colour": colour(s.name),
            }
            | ({"tool": int(owner[j])} if arm.changes else {})
            for j, s in enumerate(arm.shapes)
            if s.kind != "box"
        ],
        "ends": _b64(ends.reshape(len(times), -1)),
        "boxes": [
            {
                "name": s.name,
                "kind": "box",
                "half": _round(s.half_extents),
                "colour": colour(s.name),
            }
            | ({"tool": int(owner[j])} if arm.changes else {})
            for j, s in enumerate(arm.shapes)
            if s.kind == "box"
        ],
        "box_poses": _b64(T_box[..., :3, :4].reshape(len(times), -1)),
        "jaw_width": _b64(widths.get(arm.name, np.zeros(len(times)))),
        "label": _round(arm.pedestal.T_link_shape[:3, 3] * [1, 1, 2]),
    }
    if arm.changes:
        specs = [spec for spec, _ in arm.changes]
        now = [plan.tool_spec_at(arm.name, float(t)) for t in times]
        data["tools"] = [
            {"spec": spec, "kind": t.kind, "label": t.label} for spec, t in arm.changes
        ]
        data["tool_frames"] = _b64(np.array([specs.index(s) if s in specs else 0 for s in now],
                                            dtype=float))  # fmt: skip
    T, h = arm.pedestal.T_link_shape, arm.pedestal.half_length_m
    static = {
        "kind": "cylinder",
        "radius": arm.pedestal.radius_m,
        "p0": _round(T[:3, 3] - h * T[:3, 2]),
        "p1": _round(T[:3, 3] + h * T[:3, 2]),
        "colour": [0.35, 0.35, 0.38],
    }
    return data, static, _tcp_paths(plan, arm)


def _tcp_paths(plan: Plan, arm: ArmView) -> list[dict[str, Any]]:
    """The arm's tool's path in each step it places a part in (with tool changes, the
    TCP of the tool each segment carries)."""
    tcp_paths = []
    for step in plan.steps:
        own = [s for s in step.segments if s.arm == arm.name]
        if step.arm != arm.name or not own:
            continue
        if arm.changes:
            tools = dict(arm.changes)
            pts = np.concatenate([
                (arm.kinematics.link_frames(s.q)[:, 6]
                 @ tools[plan.tool_spec_at(arm.name, s.end_s) or ""].T_flange_tcp)[:, :3, 3]
                for s in own
            ])  # fmt: skip
        else:
            pts = np.concatenate([arm.kinematics.tcp(s.q)[:, :3, 3] for s in own])
        tcp_paths.append({"step": step.index, "arm": arm.name, "points": _b64(pts)})
    return tcp_paths


def _finishing_paths(plan: Plan) -> list[dict[str, Any]]:
    """Per part in assembly order, the points of its finishing path."""
    finishing = []
    if plan.disassembly is not None:
        for i, name in enumerate(plan.disassembly.assembly_order):
            pts = plan.disassembly.finishing_path(name)[:, :3, 3]
            finishing.append({"step": i, "part": name, "points": _b64(pts)})
    return finishing


def _staging_areas(plan: Plan, asm: Assembly) -> list[list[float]]:
    """Per placing arm, the floor rectangle [x0, y0, x1, y1] under the parts staged for it."""
    boxes: dict[str, list[NDArray[np.float64]]] = {}
    for step in plan.steps:
        mesh = asm.part(step.part).mesh
        pts = mesh.vertices @ step.T_world_staged[:3, :3].T + step.T_world_staged[:3, 3]
        boxes.setdefault(step.arm, []).append(pts[:, :2])
    out = []
    for pts_list in boxes.values():
        pts = np.concatenate(pts_list)
        lo, hi = pts.min(axis=0) - 0.03, pts.max(axis=0) + 0.03
        out.append(_round([lo[0], lo[1], hi[0], hi[1]]))
    return out
