"""``validate_plan``: replay a plan in MuJoCo, independently of the planner's own checks."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan
from furniplan.sim.arms import URGeometry, plan_geometry
from furniplan.sim.convex import approximate_pieces, convex_pieces
from furniplan.sim.replay import ReplayResult, ReplayTolerances, replay, touching_parts
from furniplan.sim.report import Collision, Drift, ValidationReport

if TYPE_CHECKING:
    import trimesh


def _in_plan_frame(assembly: Assembly, plan: Plan) -> tuple[Assembly, str]:
    """The assembly moved into the plan's world by its recorded ``T_world_assembly``."""
    dp = plan.disassembly
    if dp is None:
        return assembly, ""
    moved = assembly.transformed(dp.T_world_assembly)
    return moved, "" if moved is assembly else "assembly turned into the plan's resting pose"


def validate_plan(
    plan: Plan,
    assembly: Assembly,
    *,
    physics: bool = False,
    fastened: bool = False,
    fixed_grid: bool = False,
    tolerances: ReplayTolerances = ReplayTolerances(),  # noqa: B008 - frozen, safe as a default
) -> ValidationReport:
    """Replay ``plan`` on ``assembly`` and report collisions, limits and poses.

    assembly: as loaded (as given to the planner); it is moved into the plan's
        world by the plan's ``disassembly.T_world_assembly`` here.
    physics: also check, under gravity, that each partial assembly stands for
        ``tolerances.window_s`` after its step (``fastened`` welds placed parts
        together; they are welded anyway from the step before the first the plan
        says relies on fastening), and that each step the plan leaves to statics
        stays put under its insertion push (``sim.steady``), and that each staged
        part stands tilted 2° for the time it waits (``sim.staged_check``).
    fixed_grid: replay at the fine step everywhere rather than as the clearance
        allows (``sim.advance``): the same verdict, slower; a check of the sampling.
    """
    notes: list[str] = []
    if plan.status != "planned" or not plan.steps:
        return _nothing_to_replay(plan)
    assembly, frame_note = _in_plan_frame(assembly, plan)
    if frame_note:
        notes.append(frame_note)
    geometry = plan_geometry(plan)
    t0 = time.perf_counter()
    run = partial(replay, plan, assembly, geometry, tolerances=tolerances, fixed_grid=fixed_grid)
    result, pieces, collisions = _replay_confirmed(run, assembly, tolerances.position_m, notes)
    replay_time = time.perf_counter() - t0
    unstable: tuple[Drift, ...] = ()
    unsteady: tuple[str, ...] = ()
    falls: tuple[str, ...] = ()
    physics_time = 0.0
    if physics:
        deadline.check("the replay; not yet the stability check")
        t1 = time.perf_counter()
        settings = PhysicsSettings(tolerances.position_m, tolerances.window_s, fastened)
        unstable, unsteady, falls = _physics_checks(plan, assembly, geometry, pieces, result,
                                                    settings)  # fmt: skip
        physics_time = time.perf_counter() - t1
    ok = not (
        collisions
        or result.limit_violations
        or result.problems
        or unstable
        or unsteady
        or falls
        or any(not p.ok for p in result.pose_errors)
    )
    return ValidationReport(
        ok=ok,
        collisions=collisions,
        pose_errors=result.pose_errors,
        limit_violations=result.limit_violations,
        notes=tuple(notes),
        replay_time_s=replay_time,
        unstable=unstable,
        unsteady=unsteady,
        staged_falls=falls,
        physics_time_s=physics_time,
        samples=result.samples,
        errors=result.problems,
    )


Pieces = dict[str, tuple["trimesh.Trimesh", ...]]


def _replay_confirmed(
    run: Callable[[Pieces], ReplayResult], assembly: Assembly, tolerance_m: float, notes: list[str]
) -> tuple[ReplayResult, Pieces, tuple[Collision, ...]]:
    """The replay (``run`` on each part's convex pieces), and every collision it
    reports that the real meshes confirm; notes added to ``notes``.

    Hulls (and CoACD's pieces, hulls of parts of the mesh) cover the part, so they
    never hide a collision, but a hull may report one that is not there: the parts
    colliding by their hulls are replayed again as close pieces."""
    pieces, inexact = _convex_pieces(assembly, notes)
    result = run(pieces)
    suspects = [
        p
        for p in assembly.parts
        if p.name in inexact and p.mesh.is_watertight and _collides(p.name, result.collisions)
    ]
    for part in suspects:
        deadline.check(f"the replay; the approximate pieces of {part.name!r}")
        closer = approximate_pieces(part.mesh)
        pieces[part.name] = closer.pieces
        notes.append(f"part {part.name!r} collided by its hulls: replayed as {closer.note}")
    if suspects:
        result = run(pieces)
    if not result.collisions:  # nothing to confirm: coal and the real meshes stay unloaded
        return result, pieces, ()
    from furniplan.sim.confirm import confirm

    approximate = inexact | {p.name for p in suspects}
    checked = confirm(result.collisions, approximate, result.cell, result.times,
                      result.allowed, tolerance_m)  # fmt: skip
    notes.extend(checked.notes)
    return result, pieces, checked.collisions


@dataclass(frozen=True)
class PhysicsSettings:
    """``validate_plan``'s options for ``--physics`` (see there)."""

    tolerance_m: float
    window_s: float
    fastened: bool


def _physics_checks(
    plan: Plan,
    assembly: Assembly,
    geometry: URGeometry,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    result: ReplayResult,
    settings: PhysicsSettings,
) -> tuple[tuple[Drift, ...], tuple[str, ...], tuple[str, ...]]:
    """``--physics``: the partial assemblies that do not stand, the steps left to statics
    that move under their push, the staged parts that fall (see ``validate_plan``).
    Its simulators load only here: a replay alone needs none of them."""
    from furniplan.config import PlanConfig
    from furniplan.plan_timeline import PlanTimeline
    from furniplan.sim.physics import StabilityCheck, check_stability
    from furniplan.sim.staged_check import staged_falls
    from furniplan.sim.steady import unsteady_steps

    pairs = touching_parts(plan.T_world_base, geometry, assembly, pieces, settings.tolerance_m)
    check = StabilityCheck(frozenset(pairs), settings.fastened, _fastened_from(plan),
                           settings.window_s)  # fmt: skip
    unstable = check_stability(result.step_states, plan.T_world_base, geometry, pieces, check,
                               PlanTimeline(plan).jaw_width)  # fmt: skip
    unsteady = tuple(unsteady_steps(plan, assembly, PlanConfig()))
    meshes = {p.name: p.mesh for p in assembly.parts}
    falls = tuple(map(str, staged_falls(plan, geometry, meshes, pieces)))
    return unstable, unsteady, falls


def _fastened_from(plan: Plan) -> int | None:
    """The first step whose state the plan leaves to fastening: the one before its first
    step that relies on the parts placed being fastened (they are fastened once home)."""
    first = next((st.index for st in plan.steps if st.fasten), None)
    return None if first is None else max(0, first - 1)


def _nothing_to_replay(plan: Plan) -> ValidationReport:
    """The report on a plan with no arm steps to replay (no plan, or no arms)."""
    reason = plan.reason or "the plan has no arm steps"
    return ValidationReport(
        ok=False,
        collisions=(),
        pose_errors=(),
        limit_violations=(),
        notes=(f"nothing to replay: {reason}",),
        replay_time_s=0.0,
        errors=(f"nothing to replay: {reason}",),
    )


def _collides(name: str, collisions: tuple[Collision, ...]) -> bool:
    label = f"part {name!r}"
    return any(label in (c.body_a, c.body_b) for c in collisions)


def _convex_pieces(
    assembly: Assembly, notes: list[str]
) -> tuple[dict[str, tuple[trimesh.Trimesh, ...]], set[str]]:
    """Each part's convex pieces, as MuJoCo collides it, and the parts some of whose
    pieces are hulls (of the open mesh, or of non-convex regions); a note per part that
    is not convex."""
    pieces: dict[str, tuple[trimesh.Trimesh, ...]] = {}
    inexact: set[str] = set()
    for part in assembly.parts:
        deadline.check(f"convex pieces of {len(pieces)} of {len(assembly.parts)} parts")
        cp = convex_pieces(part.mesh)
        pieces[part.name] = cp.pieces
        if not cp.exact:
            inexact.add(part.name)
        if len(cp.pieces) > 1 or not cp.exact:
            how = f"{len(cp.pieces)} convex pieces" + ("" if cp.exact else f"; {cp.note}")
            notes.append(f"part {part.name!r} is not convex: collides as {how}")
    return pieces, inexact
