"""Tool changes within a plan: with a tool changer in the cell, an arm may carry
different tools for different steps, changing at its stand between its placements.

Which tool each arm carries is decided per attempt, once the arms of the steps are
known, simply and deterministically (``schedule``): along each arm's own parts, in
the order it places them, it keeps its tool while that tool picks the part up (the
pick table of ``graspable.py``), else it changes to the tool of its stand that picks
up the longest run of its next parts (the stand's order breaking ties); its first
tool is chosen the same way. An arm without a changer keeps one tool.

A step is planned with the tools both arms carry during it (each pair of tools its
own ``Attempt``: problem, motion, grasps and caches, the counters shared), the
placing arm's change (``visit_dock``) done while it is free, after it let go of
its hold and before it fetches its part, the other arm holding meanwhile: a joint
path with the old tool to ``DOCK_RISE_M`` above the dock, straight down onto it,
still for the changer's ``change_s``, straight up with the new tool, then on to
the pick. Every piece is checked among the parts placed and staged, the other arm
where it stands, with the tool actually mounted, and timed within the arm's limits.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.plan import Event
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool import Tool
from furniplan.robot.workcell import Workcell
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.dock_line import DOCK_RISE_M, line_down
from furniplan.two_arm.failures import PlacementFailed, StepFailed
from furniplan.two_arm.scene import Layout
from furniplan.two_arm.timeline import Timeline

Config = tuple[tuple[str, str], ...]
"""The tools both arms carry during a step: ((arm, spec), ...) in the cell's arm order."""


@dataclass(frozen=True)
class ChangeOffer:
    """What an arm may carry in a plan with tool changes: ``specs``, arm → the specs
    it may take, best first (an arm with a changer: its stand's tools; without one:
    its one tool); ``picks``: (part, spec) → whether that tool picks the part up;
    ``tools``: spec → the tool."""

    specs: Mapping[str, tuple[str, ...]]
    picks: Callable[[str, str], bool]
    tools: Mapping[str, Tool]


@dataclass(frozen=True)
class Change:
    """A tool change of the placing arm at the start of its step: ``old`` and ``new``
    specs, ``run`` the attempt of the tools before it (the old tool on the arm)."""

    old: str
    new: str
    run: object  # Attempt (typed loosely: attempt.py imports this module)


@dataclass(frozen=True)
class Schedule:
    """The tools of an attempt: per step, both arms' tools during it (after its change),
    and the changes, step index → (arm, old spec, new spec)."""

    configs: tuple[Config, ...]
    changes: Mapping[int, tuple[str, str, str]]

    def first_tools(self) -> dict[str, str]:
        """Arm → the tool it starts the plan with."""
        first = dict(self.configs[0]) if self.configs else {}
        for _, (arm, old, _) in sorted(self.changes.items()):
            first.setdefault(arm, old)
        return first

    def arm_tools(self) -> dict[str, list[str]]:
        """Arm → every spec it carries, in the order it takes them."""
        out: dict[str, list[str]] = {}
        for arm, spec in self.first_tools().items():
            out[arm] = [spec]
        for _, (arm, _, new) in sorted(self.changes.items()):
            if new not in out[arm]:
                out[arm].append(new)
        return out


def schedule(
    offer: ChangeOffer, order: Sequence[str], arms: Sequence[str], names: Sequence[str]
) -> Schedule | StepFailed:
    """Each arm's tool for each step (see module), or the first step whose arm has no
    tool that picks its part up."""
    per_part: dict[int, str] = {}
    for arm in names:
        mine = [i for i, a in enumerate(arms) if a == arm]
        current: str | None = None
        for k, i in enumerate(mine):
            part = order[i]
            if current is not None and offer.picks(part, current):
                per_part[i] = current
                continue
            best = _longest_run(offer, offer.specs[arm], [order[j] for j in mine[k:]])
            if best is None:
                return StepFailed(i, part, arm, _none_picks(offer, arm, part))
            per_part[i] = current = best
    # Before its first placement an arm carries its first tool.
    carried = {
        a: next((per_part[i] for i, b in enumerate(arms) if b == a), offer.specs[a][0])
        for a in names
    }
    configs: list[Config] = []
    changes: dict[int, tuple[str, str, str]] = {}
    for i, arm in enumerate(arms):
        if per_part[i] != carried[arm]:
            changes[i] = (arm, carried[arm], per_part[i])
            carried[arm] = per_part[i]
        configs.append(tuple((a, carried[a]) for a in names))
    return Schedule(tuple(configs), changes)


def _longest_run(offer: ChangeOffer, specs: Sequence[str], parts: Sequence[str]) -> str | None:
    """Of ``specs`` that pick up ``parts[0]``, the one picking up most of ``parts`` in a
    row from the first (the first such spec on a tie); None when none picks it up."""
    best, best_run = None, 0
    for spec in specs:
        run = 0
        for p in parts:
            if not offer.picks(p, spec):
                break
            run += 1
        if run > best_run:
            best, best_run = spec, run
    return best


def _none_picks(offer: ChangeOffer, arm: str, part: str) -> str:
    tools = ", ".join(offer.specs[arm])
    return f"no tool arm {arm} may carry ({tools}) picks part {part!r} up"


class Tooling:
    """The attempts of each pair of tools of a plan with tool changes, made when first
    needed by ``make_run`` (a motion → its ``attempt.Attempt``), sharing the counters
    of work; ``last``: the last attempt's schedule."""

    def __init__(
        self, base: ArmMotion, offer: ChangeOffer, make_run: Callable[[ArmMotion], object]
    ) -> None:
        self.base, self.offer, self._make_run = base, offer, make_run
        self._runs: dict[Config, object] = {}
        self.last: Schedule | None = None

    @property
    def cell(self) -> Workcell:
        return self.base.problem.workcell

    def run(self, config: Config) -> object:
        """The attempt (``attempt.Attempt``) planning with tools ``config``."""
        known = self._runs.get(config)
        if known is None:
            cell = self.cell.with_tools({a: self.offer.tools[s] for a, s in config})
            kin = {a: cell.kinematics(a) for a in cell.arm_names}
            motion = ArmMotion(replace(self.base.problem, workcell=cell, kin=kin))
            motion.stats = self.base.stats
            known = self._runs[config] = self._make_run(motion)
        return known

    def schedule(self, order: Sequence[str], arms: Sequence[str]) -> Schedule | StepFailed:
        out = schedule(self.offer, order, arms, self.cell.arm_names)
        if isinstance(out, Schedule):
            self.last = out
        return out

    def change_of(self, sched: Schedule, i: int) -> Change | None:
        """The change at step ``i`` of ``sched``, with the attempt of the tools before it."""
        found = sched.changes.get(i)
        if found is None:
            return None
        arm, old, new = found
        before = tuple((a, old if a == arm else s) for a, s in sched.configs[i])
        return Change(old, new, self.run(before))


def visit_dock(
    motion: ArmMotion,
    change: Change,
    written: tuple[Timeline, list[Event]],
    states: tuple[ArmState, ArmState],
    everything: Mapping[str, NDArray[np.float64]],
    part: str,
) -> ArmState:
    """The placing arm's tool change before it fetches ``part``, written on its
    timeline and the step's events (``written``): from where it stands (``states``:
    placing, other) with the old tool to above its dock, down, still while the tool is
    changed, up with the new tool (``motion``'s); the arm's state above the dock.
    ``PlacementFailed`` when no way is free."""
    line, events = written
    arm = line.arm
    s_p, s_o = states
    old: ArmMotion = change.run.motion  # type: ignore[attr-defined]
    cell = motion.problem.workcell
    changer = cell.changer_of(arm)
    if changer is None:
        raise PlacementFailed(f"arm {arm} has no tool changer to change its tool at")
    if s_p.holding is not None:
        raise PlacementFailed(
            f"arm {arm} changes its tool only once free, and still holds {s_p.holding[0]!r}"
        )
    other = motion.problem.other(arm)
    old.set_grip(other, s_o.grip_m)
    old.set_grip(arm, 0.0)
    layout = Layout(s_o.q, everything)
    before = old.scenes(arm, layout, "dock")
    after = motion.scene(arm, layout, "dock")
    flange = ArmKinematics(cell.model_of(arm), cell.mount(arm).T_world_base, np.eye(4))
    T_above = changer.T_world_dock.copy()
    T_above[2, 3] += DOCK_RISE_M
    why = "no inverse-kinematics solution above the dock"
    near = sorted(flange.ik(T_above, q_ref=s_p.q), key=lambda s: float(np.linalg.norm(s.q - s_p.q)))
    for sol in near:
        down = line_down(flange, before.fine, sol.q, changer.T_world_dock, old.resolution_rad(arm))
        up = line_down(flange, after, sol.q, changer.T_world_dock, motion.resolution_rad(arm))
        if down is None or up is None:
            why = "the straight stretch onto the dock collides or leaves its IK branch"
            continue
        path = old.joint_path(before, s_p.q, sol.q, ("dock", part, arm))
        if path.q is None:
            why = f"no joint path to above the dock with the old tool ({path.status})"
            continue
        going = Timeline(old, arm, line.t)
        going.path("transit", path.q, None, before.fine)
        going.line("dock", down, None)
        events.append(
            Event(going.t, arm, "tool_change", part, tool=change.new, from_tool=change.old,
                  duration_s=changer.change_s)
        )  # fmt: skip
        going.still("change", down[-1], None, going.t + changer.change_s)
        line.segments += going.segments
        line.t = going.t
        line.line("dock", up[::-1], None)
        return ArmState(up[0], None, 0.0)
    raise PlacementFailed(f"tool change {change.old} → {change.new} at arm {arm}'s stand: {why}")
