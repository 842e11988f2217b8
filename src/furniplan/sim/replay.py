"""Kinematic replay of a plan in MuJoCo: contacts, joint limits, poses.

Both arms are driven through their trajectories, sampled as densely as the
clearance needs (``advance.py``: coarsely in free space, at fine steps where
bodies are close, at every segment and step boundary); parts held by
suction follow the tool rigidly (T_world_part = T_world_tcp · inv(T_part_tcp)),
parts released stay where they were let go, parts not yet picked wait at their
staging poses. Every contact deeper than the tolerance is reported, except the
cup against the part it holds and what the finished assembly itself contains
(parts touching or overlapping each other or the floor at their final poses
may do so by as much as they do there).

The cell posed at an instant is ``cell.py``'s, the pick checks ``grip_checks.py``'s,
the merging of contacts over samples ``contact_log.py``'s, the joint limits
``limits.py``'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.plan import Plan
from furniplan.plan_timeline import REST_Q, PlanTimeline
from furniplan.sim.advance import Advance
from furniplan.sim.arm_body import TOOL_LINK
from furniplan.sim.arms import URGeometry
from furniplan.sim.cell import Cell
from furniplan.sim.contact_log import ContactLog, pair_key
from furniplan.sim.grip_checks import pose_error
from furniplan.sim.limits import limit_violations
from furniplan.sim.mjcf import Entity, PartBody, SceneOptions, build_scene
from furniplan.sim.report import Collision, LimitViolation, PoseError

if TYPE_CHECKING:
    import trimesh


@dataclass(frozen=True, eq=False)
class StepState:
    """The cell at the end of one step, for the gravity check.

    q: arm → (6,) joints; part_poses: part → (4, 4) for the parts picked so far;
    held: part → the arm holding it at that instant; tools: arm → the record of the
    tool on it then, in a plan with tool changes (empty: each arm's one tool).
    """

    step: int
    time_s: float
    q: dict[str, NDArray[np.float64]]
    part_poses: dict[str, NDArray[np.float64]]
    held: dict[str, str]
    tools: dict[str, dict[str, object]] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """What the replay found, and (to look again at its collisions) the cell it posed,
    its sample instants ``times`` (s,) and the contact depth ``allowed`` per pair."""

    collisions: tuple[Collision, ...]
    pose_errors: tuple[PoseError, ...]
    limit_violations: tuple[LimitViolation, ...]
    problems: tuple[str, ...]
    step_states: tuple[StepState, ...]
    samples: int
    cell: Cell
    times: NDArray[np.float64]
    allowed: dict[tuple[str, str], float]


def final_contacts(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    margin_m: float = 0.0,
) -> list[tuple[Entity, Entity, float]]:
    """Part-part and part-floor pairs closer than ``margin_m`` at the final poses,
    each with its signed distance (m, negative when they overlap)."""
    scene = build_scene(
        T_world_base,
        geometry,
        [PartBody(p.name, pieces[p.name], p.T_world_part) for p in assembly.parts],
        options=SceneOptions(margin_m=margin_m),
    )
    for arm in scene.arm_qadr:
        scene.set_arm(arm, REST_Q)
    scene.kinematics()
    d = scene.data
    out = []
    for k in range(d.ncon):
        g1, g2 = d.contact.geom[k]
        e1, e2 = scene.geom_entity[g1], scene.geom_entity[g2]
        if e1.kind != "arm" and e2.kind != "arm":
            out.append((e1, e2, float(d.contact.dist[k])))
    return out


def baseline_depths(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
) -> dict[tuple[str, str], float]:
    """Penetration depth (m) of each part-part and part-floor pair at the final poses."""
    depths: dict[tuple[str, str], float] = {}
    for e1, e2, dist in final_contacts(T_world_base, geometry, assembly, pieces):
        key = pair_key(e1, e2)
        depths[key] = max(depths.get(key, 0.0), -dist)
    return depths


def touching_parts(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    contact_m: float,
) -> set[tuple[str, str]]:
    """Pairs of part names within ``contact_m`` of each other at the final poses."""
    pairs = set()
    for e1, e2, _ in final_contacts(T_world_base, geometry, assembly, pieces, contact_m):
        if e1.kind == "part" and e2.kind == "part" and e1.part and e2.part:
            pairs.add((min(e1.part, e2.part), max(e1.part, e2.part)))
    return pairs


@dataclass(frozen=True)
class ReplayTolerances:
    """What the replay lets pass: a contact up to ``position_m`` deeper than in the
    finished assembly, a part up to ``position_m`` and ``rotation_deg`` off its pose;
    and how long each partial assembly must stand under ``--physics`` (s)."""

    position_m: float = 1e-3
    rotation_deg: float = 0.25
    window_s: float = 0.5

    def accepts(self, dp_mm: float, dr_deg: float) -> bool:
        return dp_mm <= self.position_m * 1e3 and dr_deg <= self.rotation_deg


_JOINT_STEP_RAD = 0.01


def replay(
    plan: Plan,
    assembly: Assembly,
    geometry: URGeometry,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    *,
    tolerances: ReplayTolerances = ReplayTolerances(),  # noqa: B008 - frozen, safe as a default
    fixed_grid: bool = False,
) -> ReplayResult:
    """Drive the plan through MuJoCo kinematically and collect what goes wrong.

    pieces: part name → convex meshes (part frame) standing in for it.
    The fine step, where bodies are close (``advance``): no joint turns more than
    ``_JOINT_STEP_RAD``, no arm or part point moves more than 5 mm, or half the
    thinnest part if thinner, between samples.
    fixed_grid: sample at the fine step everywhere, as a check of the sampling.
    """
    tol = tolerances
    joint_step_rad = _JOINT_STEP_RAD
    timeline = PlanTimeline(plan)
    problems = list(timeline.problems) + _placement_problems(plan, assembly)
    steps_by_part = {s.part: s for s in plan.steps}
    parts = [p for p in assembly.parts if p.name in steps_by_part]
    motion_step_m = min([5e-3] + [0.5 * p.thickness_m for p in assembly.parts])

    cell = Cell(plan, parts, geometry, pieces, timeline)
    allowed = baseline_depths(plan.T_world_base, geometry, assembly, pieces)
    pose_errors = [
        PoseError(h.part, "pick", dp, dr, tol.accepts(dp, dr), h.start_s)
        for h, (dp, dr) in zip(timeline.holds, cell.pick_errors, strict=True)
    ]
    bps = timeline.breakpoints()
    steps = (joint_step_rad, motion_step_m)
    sampler = Advance(cell, geometry, bps, steps, gap_m=tol.position_m, fixed=fixed_grid)
    step_ends = {s.end_s: s.index for s in plan.steps}
    log = ContactLog()
    step_states: list[StepState] = []
    sampled: list[float] = []
    t_next: float | None = 0.0
    while t_next is not None:
        t, n = t_next, len(sampled)
        if n % 64 == 0:
            deadline.check(f"{n} samples replayed, to {t:.1f} of {bps[-1]:.1f} s")
        holders = cell.set_time(t)
        _log_contacts(cell, holders, allowed, tol, log, (n, t))
        if t in step_ends:
            placed = [p for p in parts if steps_by_part[p.name].index <= step_ends[t]]
            step_states.append(_step_state(cell, step_ends[t], t, placed, holders))
        sampled.append(t)
        t_next = sampler.next_time(t, holders)
    times = np.array(sampled)
    for p in parts:
        dp, dr = pose_error(cell.scene.part_pose(p.name), p.T_world_part)
        pose_errors.append(
            PoseError(p.name, "final", dp, dr, tol.accepts(dp, dr), float(times[-1]))
        )
    problems += _tool_change_problems(cell)  # poses the cell again: after the final poses
    return ReplayResult(
        log.finish(),
        tuple(pose_errors),
        tuple(limit_violations(timeline, geometry)),
        tuple(problems),
        tuple(sorted(step_states, key=lambda s: s.step)),
        len(times),
        cell,
        times,
        allowed,
    )


_DOCK_TOL_M = 1e-3


def _tool_change_problems(cell: Cell) -> list[str]:
    """Each tool change made still, the arm's flange (its site in the scene) at its
    changer's dock as the plan's cell records it, pointing down."""
    plan, tl, scene = cell.plan, cell.timeline, cell.scene
    arms = (plan.cell or {}).get("arms", {})
    out = []
    for e in plan.tool_changes:
        at = f"arm {e.arm}'s tool change at {e.time_s:.2f} s"
        changer = arms.get(e.arm, {}).get("tool_changer")
        if changer is None:
            out.append(f"{at}: the plan's cell gives the arm no tool changer")
            continue
        qs = np.array([tl.q(e.arm, t) for t in np.linspace(e.time_s, e.time_s + e.duration_s, 11)])
        if np.abs(qs - qs[0]).max() > 1e-6:
            out.append(f"{at}: the arm moves while it changes its tool")
        cell.set_time(e.time_s)
        F = scene.site_pose(scene.flange_site[e.arm])
        off = float(np.linalg.norm(F[:3, 3] - np.asarray(changer["stand_m"], dtype=float)))
        if off > _DOCK_TOL_M or F[2, 2] > -1.0 + 1e-6:
            out.append(
                f"{at}: the flange is {off * 1e3:.1f} mm from the dock, or not pointing down"
            )
    return out


def _placement_problems(plan: Plan, assembly: Assembly) -> list[str]:
    """Steps placing parts the assembly lacks, and parts no step places."""
    names = set(assembly.names)
    placed = {s.part for s in plan.steps}
    problems = [
        f"step {s.index} places {s.part!r}, which is not in the assembly"
        for s in plan.steps
        if s.part not in names
    ]
    return problems + [
        f"part {name!r} is never placed by the plan"
        for name in assembly.names
        if name not in placed
    ]


def _log_contacts(
    cell: Cell,
    holders: dict[str, str],
    allowed: dict[tuple[str, str], float],
    tol: ReplayTolerances,
    log: ContactLog,
    when: tuple[int, float],
) -> None:
    """Log the contacts of the cell as posed at ``when`` (the sample's index, its time)
    deeper than the tolerance beyond what the finished assembly has, but the cup on its
    part."""
    sample, t = when
    scene, d = cell.scene, cell.scene.data
    if not d.ncon:
        return
    dist = d.contact.dist[: d.ncon]
    for k in map(int, np.nonzero(dist < -tol.position_m)[0]):
        g1, g2 = d.contact.geom[k]
        e1, e2 = scene.geom_entity[g1], scene.geom_entity[g2]
        depth = -float(dist[k])
        if _cup_on_its_part(e1, e2, holders):
            continue
        key = pair_key(e1, e2)
        if depth <= allowed.get(key, 0.0) + tol.position_m:
            continue
        shapes = tuple(sh.name for g in (g1, g2) if (sh := scene.geom_shape[g]) is not None)
        step = cell.timeline.step_at(t)
        log.add(key, (sample, t, step), depth, d.contact.pos[k].copy(), shapes)


def _step_state(
    cell: Cell, step: int, t: float, placed: list[Part], holders: dict[str, str]
) -> StepState:
    """The cell at the end of step ``step`` (time t), the ``placed`` parts posed."""
    timeline = cell.timeline
    return StepState(
        step,
        t,
        {a: timeline.q(a, t) for a in timeline.arms},
        {p.name: cell.scene.part_pose(p.name) for p in placed},
        holders,
        {a: cell.plan.tool_at(a, t) for a in timeline.arms} if cell.plan.arm_tools else {},
    )


def _cup_on_its_part(e1: Entity, e2: Entity, holders: dict[str, str]) -> bool:
    for tool, part in ((e1, e2), (e2, e1)):
        if tool.kind == "arm" and tool.link == TOOL_LINK and part.kind == "part":
            return holders.get(part.part or "") == tool.arm
    return False
