"""One attempt: with the current choices, a grasp per part, the parts staged, and
every step placed in order (reusing the cached steps); the first failed step is
raised as ``StepFailed``."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan.assembly.arm_staging import stage_for
from furniplan.assembly.choices import Choices, arms_for
from furniplan.assembly.context import ArmState, PlanContext
from furniplan.assembly.failures import PlacementFailed, StagingFailed, StepFailed
from furniplan.assembly.grasp_choice import GraspChoice
from furniplan.assembly.next_arm import NextArm, next_arm_paths
from furniplan.assembly.placement import place_part
from furniplan.assembly.step_cache import StepCache
from furniplan.plan import Event, Step
from furniplan.robot.grasp import Grasp

_LOG = logging.getLogger(__name__)


def _next_arm(ctx: PlanContext, grasps: GraspChoice, name: str, arm: str) -> NextArm:
    """The ways ``arm`` brings part ``name`` home with its usable grasps, the best
    first (not the attempt's choice: a placement then does not depend on the next
    step's grasp, and a restart that changes only that grasp reuses it)."""
    return next_arm_paths(ctx, name, arm, grasps.usable(name, arm))


def attempt(
    ctx: PlanContext,
    grasps: GraspChoice,
    choices: Choices,
    staging: Mapping[str, NDArray[np.float64]] | None,
    cache: StepCache,
) -> tuple[list[Step], list[Event]]:
    """The steps and events of every part placed with ``choices`` (``staging``: the
    given staged poses, else staged for the attempt's arms and grasps); raises
    ``StepFailed`` for the first step that fails."""
    order = ctx.plan.assembly_order
    arms = arms_for(order, choices, ctx.workcell.arm_names)
    chosen = _chosen_grasps(grasps, choices, order, arms)
    staged = _staged(ctx, staging, arms, chosen)
    choices.regrasped.clear()
    choices.regrasp_failed.clear()
    states = {a: ArmState(ctx.workcell.home(a)) for a in ctx.workcell.arm_names}
    placed: dict[str, NDArray[np.float64]] = {}
    waiting = dict(staged)
    steps: list[Step] = []
    events: list[Event] = []
    t = 0.0
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        command_deadline.check(f"{i} of {len(order)} parts placed in this attempt")
        nxt = order[i + 1] if i + 1 < len(order) else None
        keys = cache.keys(i, name, arm, chosen[name], states, placed, waiting, t, nxt,
                          None if nxt is None else arms[i + 1], i in choices.regrasp)  # fmt: skip
        res = cache.get(ctx, keys, name, chosen[name], waiting)
        if res is None:
            try:
                res = place_part(
                    ctx, i, name, arm, chosen[name], staged[name], states, placed, waiting, t,
                    last=i == len(order) - 1, next_part=nxt, regrasp=i in choices.regrasp,
                    next_arm=None if nxt is None else _next_arm(ctx, grasps, nxt, arms[i + 1]),
                )  # fmt: skip
            except PlacementFailed as err:
                res = err
            cache.put(keys, waiting, res)
        if isinstance(res, PlacementFailed):
            _LOG.debug("step %d (%s, arm %s) failed: %s", i + 1, name, arm, res.cause)
            failure = StepFailed(i, name, arm, res.cause, res.budget, res.other_arm)
            held = states[ctx.other(arm)]
            if held.holding is not None:
                failure.holder = (ctx.other(arm), held.q)
            raise failure
        _LOG.debug("step %d (%s, arm %s) placed, regrasp: %s", i + 1, name, arm, res.regrasped)
        if res.regrasped:
            choices.regrasped.add(i)
        if res.regrasp_failed:
            choices.regrasp_failed.add(i)
        steps.append(
            Step(i, name, arm, res.hold_arm, chosen[name], staged[name], res.segments,
                 res.start_s, res.end_s)
        )  # fmt: skip
        events += res.events
        states = res.states
        placed[name] = ctx.plan.finishing_path(name)[-1]
        del waiting[name]
        t = res.end_s
    return steps, events


def _chosen_grasps(
    grasps: GraspChoice, choices: Choices, order: tuple[str, ...], arms: list[str]
) -> dict[str, Grasp]:
    """Each part's grasp of the choices' rank among its arm's usable ones."""
    chosen: dict[str, Grasp] = {}
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        usable = grasps.usable(name, arm)
        rank = choices.grasp_rank.get(name, 0)
        if not usable:
            raise StepFailed(i, name, arm, grasps.none_usable(name, arm))
        if rank >= len(usable):
            raise StepFailed(
                i, name, arm,
                f"no further grasp of part {name!r} that arm {arm} reaches all along its "
                f"finishing path ({len(usable)} tried)",
            )  # fmt: skip
        chosen[name] = usable[rank]
    return chosen


def _staged(
    ctx: PlanContext,
    staging: Mapping[str, NDArray[np.float64]] | None,
    arms: list[str],
    chosen: Mapping[str, Grasp],
) -> dict[str, NDArray[np.float64]]:
    """Where the parts wait: as given, or staged for these arms and grasps (a part that
    finds no place fails its step)."""
    order = ctx.plan.assembly_order
    with ctx.stats.timed("staging"):
        if staging is None:
            try:
                return stage_for(ctx, dict(zip(order, arms, strict=True)), chosen)
            except StagingFailed as err:
                bad = order.index(err.part)
                raise StepFailed(bad, err.part, arms[bad], err.reason) from None
        return {n: np.asarray(staging[n], dtype=float) for n in order}
