"""One attempt: with the current choices, a grasp per part, the parts staged, and
every step placed in order (reusing the cached steps); the first failed step is
raised as ``StepFailed``. With tool changes each step is planned by the attempt of
the tools both arms carry during it (``tool_changes.py``)."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan.grasps.grasp import Grasp
from furniplan.plan import Event, RackWall, Step
from furniplan.robot.workcell import Obstacle
from furniplan.staging.resting import rest_tip_deg
from furniplan.staging.staging_failure import StagingFailed
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_staging import stage_for, stage_for_tools, staged_racks
from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.choices import Choices, arms_for
from furniplan.two_arm.failures import PlacementFailed, StepFailed
from furniplan.two_arm.grasp_choice import GraspChoice
from furniplan.two_arm.next_arm import NextArm, next_arm_paths
from furniplan.two_arm.part_shapes import box_shape
from furniplan.two_arm.placement import PlacementResult, place_part
from furniplan.two_arm.step_cache import StepCache
from furniplan.two_arm.step_input import StepInput
from furniplan.two_arm.tool_changes import Schedule, Tooling

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Attempt:
    """What an attempt plans with: the motion service, the order's caches, the grasps
    and the placements made before (``steps``)."""

    motion: ArmMotion
    caches: PlanCaches
    grasps: GraspChoice
    steps: StepCache
    tooling: Tooling | None = None  # tool changes: each step's tools (``tool_changes``)

    def run_of(self, index: int) -> Attempt:
        """The attempt of step ``index``'s tools in the last schedule (itself without
        tool changes)."""
        tooling = self.tooling
        if tooling is None or tooling.last is None or index >= len(tooling.last.configs):
            return self
        run = tooling.run(tooling.last.configs[index])
        assert isinstance(run, Attempt)
        return run


def _next_arm(run: Attempt, name: str, arm: str) -> NextArm:
    """The ways ``arm`` brings part ``name`` home with its usable grasps, the best
    first (not the attempt's choice: a placement then does not depend on the next
    step's grasp, and a restart that changes only that grasp reuses it)."""
    return next_arm_paths(run.motion, run.caches, name, arm, run.grasps.usable(name, arm))


def _placement(here: Attempt, step: StepInput) -> PlacementResult | PlacementFailed:
    """``step`` placed by ``here``, remembered across attempts; a step with a tool
    change is planned afresh (its placement depends on the tools before it)."""
    if step.change is not None:
        return place_part(here.motion, here.caches, step)
    keys = here.steps.keys(step)
    res = here.steps.get(here.motion, keys, step)
    if res is None:
        res = place_part(here.motion, here.caches, step)
        here.steps.put(keys, step.waiting, res)
    return res


def _step_failed(step: StepInput, res: PlacementFailed, other: str) -> StepFailed:
    """Why ``step`` failed, with where the ``other`` arm holds the assembly, if it does."""
    _LOG.debug("step %d (%s, arm %s) failed: %s", step.index + 1, step.part, step.arm, res.cause)
    failure = StepFailed(step.index, step.part, step.arm, res.cause, res.budget, res.other_arm)
    held = step.states[other]
    if held.holding is not None:
        failure.holder = (other, held.q)
    return failure


def attempt(
    run: Attempt,
    choices: Choices,
    staging: Mapping[str, NDArray[np.float64]] | None,
) -> tuple[list[Step], list[Event]] | StepFailed:
    """The steps and events of every part placed with ``choices`` (``staging``: the
    given staged poses, else staged for the attempt's arms and grasps), or the first
    step that fails."""
    motion = run.motion
    problem = motion.problem
    order = problem.order
    arms = arms_for(order, choices, problem.workcell.arm_names)
    sched: Schedule | None = None
    if run.tooling is not None:
        planned = run.tooling.schedule(order, arms)
        if isinstance(planned, StepFailed):
            return planned
        sched = planned
    runs = [run.run_of(i) for i in range(len(order))]
    try:
        chosen = _chosen_grasps(runs, choices, order, arms)
        staged = _staged(run, staging, arms, chosen, runs)
    except StepFailed as failed:
        return failed
    # Staged by the planner, a part the floor holds only balanced waits in a rack;
    # where the user stages the parts, the user's fixtures hold them.
    racks: dict[str, tuple[Obstacle, ...]] = {}
    if staging is None:
        for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
            one = staged_racks(runs[i].motion.problem, {name: arm}, chosen, {name: staged[name]})
            racks.update(one)
    walls = {_wall_key(o): o for rack in racks.values() for o in rack}
    fixtures = {k: box_shape(k, o.half_extents_m) for k, o in walls.items()}
    for r in {id(r): r for r in [run, *runs]}.values():
        r.motion.fixtures = fixtures
    choices.regrasped.clear()
    choices.regrasp_failed.clear()
    states = {a: ArmState(problem.workcell.home(a)) for a in problem.workcell.arm_names}
    placed: dict[str, NDArray[np.float64]] = {}
    # A rack stays where it stands all plan long: its walls wait like staged parts.
    waiting = dict(staged) | {k: o.T_world_box for k, o in walls.items()}
    steps: list[Step] = []
    events: list[Event] = []
    t = 0.0
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        command_deadline.check(f"{i} of {len(order)} parts placed in this attempt")
        nxt = order[i + 1] if i + 1 < len(order) else None
        here = runs[i]
        change = None if sched is None or run.tooling is None else run.tooling.change_of(sched, i)
        step = StepInput(
            i, name, arm, chosen[name], staged[name], states, placed, waiting, t, nxt,
            regrasp=i in choices.regrasp,
            next_arm=None if nxt is None else _next_arm(runs[i + 1], nxt, arms[i + 1]),
            ways=_next_arm(here, name, arm) if placed else None,
            change=change,
        )  # fmt: skip
        res = _placement(here, step)
        if isinstance(res, PlacementFailed):
            return _step_failed(step, res, problem.other(arm))
        _LOG.debug("step %d (%s, arm %s) placed, regrasp: %s", i + 1, name, arm, res.regrasped)
        if res.regrasped:
            choices.regrasped.add(i)
        if res.regrasp_failed:
            choices.regrasp_failed.add(i)
        hold = res.hold
        steps.append(
            Step(i, name, arm, hold.arm, chosen[name], staged[name], res.segments, *res.span_s,
                 held_part=hold.part, unheld=hold.reason, fasten=hold.fasten,
                 staged_tip_deg=round(rest_tip_deg(problem.assembly.part(name),
                                                   staged[name][:3, :3]), 3),
                 rack=_walls_record(racks.get(name, ())),
                 tools={} if sched is None else dict(sched.configs[i]))
        )  # fmt: skip
        events += res.events
        states = res.states
        placed = {**placed, name: problem.final_pose(name)}
        waiting = {n: T for n, T in waiting.items() if n != name}
        t = res.span_s[1]
    return steps, events


def _wall_key(o: Obstacle) -> str:
    """A wall's name among the scene's shapes: its size too, as another attempt's rack
    for the same part may differ."""
    w, t, h = (2e3 * float(v) for v in o.half_extents_m)
    return f"{o.name} ({w:.0f} × {t:.0f} × {h:.0f} mm)"


def _walls_record(walls: tuple[Obstacle, ...]) -> tuple[RackWall, ...]:
    return tuple(RackWall(o.name, o.T_world_box, o.half_extents_m) for o in walls)


def _chosen_grasps(
    runs: list[Attempt], choices: Choices, order: tuple[str, ...], arms: list[str]
) -> dict[str, Grasp]:
    """Each part's grasp of the choices' rank among its arm's usable ones (with the
    tool its arm carries for it: ``runs``, each step's attempt)."""
    chosen: dict[str, Grasp] = {}
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        grasps = runs[i].grasps
        usable = grasps.usable(name, arm)
        rank = choices.grasp_rank.get(name, 0)
        if not usable:
            # A cup point nearer the part's centre of mass than the sampled ones may hold.
            unproven = grasps.cup_dropped(name, arm)
            raise StepFailed(i, name, arm, grasps.none_usable(name, arm), budget=unproven)
        if rank >= len(usable):
            raise StepFailed(
                i, name, arm,
                f"no further grasp of part {name!r} that arm {arm} reaches all along its "
                f"finishing path ({len(usable)} tried)",
            )  # fmt: skip
        chosen[name] = usable[rank]
    return chosen


def _staged(
    run: Attempt,
    staging: Mapping[str, NDArray[np.float64]] | None,
    arms: list[str],
    chosen: Mapping[str, Grasp],
    runs: list[Attempt],
) -> dict[str, NDArray[np.float64]]:
    """Where the parts wait: as given, or staged for these arms and grasps (each part
    for the tool its arm carries for it: ``runs``, each step's attempt; a part that
    finds no place fails its step)."""
    order = run.motion.problem.order
    with run.motion.stats.timed("staging"):
        if staging is None:
            try:
                if run.tooling is not None:
                    motions = {n: r.motion for n, r in zip(order, runs, strict=True)}
                    return stage_for_tools(run.motion, run.caches, dict(zip(order, arms,
                                           strict=True)), chosen, motions)  # fmt: skip
                return stage_for(run.motion, run.caches, dict(zip(order, arms, strict=True)),
                                 chosen)  # fmt: skip
            except StagingFailed as err:
                bad = order.index(err.part)
                raise StepFailed(bad, err.part, arms[bad], err.reason) from None
        return {n: np.asarray(staging[n], dtype=float) for n in order}
