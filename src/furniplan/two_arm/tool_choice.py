"""``--tool auto``: the tool each arm carries, picked from the tools on offer.

One table says which tool picks each part up from the floor (its grasps of the
part alone, with a way for the part to wait on the floor), each entry worked out
once, when the ranking first needs it (``RankedPairs``). The pairs of tools (one
per arm) are ranked by how well they cover the parts and the holds: first those
that pick up every part, then those where more parts can be placed by either arm
(so the arms can alternate, each holding while the other places: where one arm
must place every part, the other must make room for each), then those whose arms
can hold more parts home in the finished assembly, where a holder has least room
(``hold_reach.py``), then the offer's order. A pair that leaves a part to no tool
is refused at once. The others are planned in turn, in rounds of growing budgets
of work counted in validity checks and jaw grasp frames (``PAIR_BUDGETS``,
``PlanStats.work``; each resting pose gets the round's budget afresh), so the same
input gives the same choice on a loaded machine;
reach and floor clearance are checked by the planner, in each resting pose. "No Plan
Possible" only when every pair is proven impossible.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from itertools import product
from typing import overload

from furniplan.deadline import Termination
from furniplan.plan import Plan, ToolChoice
from furniplan.robot.tool import Tool, VacuumTool
from furniplan.two_arm.graspable import Coverage, worked_out
from furniplan.two_arm.outcome import Failure, Status, failure_of

_LOG = logging.getLogger(__name__)

PAIR_BUDGETS = (300_000, 1_500_000)
"""The work a pair of tools may take, in validity checks, in each round: every pair
gets the first budget before any gets the second (a plan of the shipped bookshelf
takes about 70 000, of the IKEA models that plan 45 000 to 130 000), so a pair whose
search is long does not take the time of the pairs after it."""


@dataclass(frozen=True)
class ToolPair:
    """A tool per arm (arm → tool) and why it ranks where it does."""

    tools: Mapping[str, Tool]
    uncovered: tuple[str, ...]  # parts no tool of the pair picks up
    holds: int  # (part, arm) pairs where the arm holds the part home, all else placed
    either: int  # parts both tools pick up

    @property
    def specs(self) -> str:
        """As ``--tool`` gives it: "A=suction:30,B=2f85"."""
        return ",".join(f"{a}={t.spec}" for a, t in sorted(self.tools.items()))


def ranked_pairs(
    cover: Coverage,
    arms: Sequence[str],
    holds: Mapping[tuple[str, str, str], bool],
    offers: Mapping[str, Sequence[str]] | None = None,
) -> list[ToolPair]:
    """Every pair of the covered tools on ``arms``, best first (see module); ``holds``:
    (tool spec, arm, part) → whether the arm holds the part home (``hold_reach``);
    ``offers``: arm → the specs it may carry (default: every tool of ``cover``)."""
    return list(RankedPairs(cover, arms, holds, offers))


class RankedPairs(Sequence[ToolPair]):
    """``ranked_pairs`` worked out as far as it is read: the pick verdicts and holds a
    pair's rank needs are asked for (and searched, ``PickVerdicts``, ``LazyHolds``) only
    while that pair could still come next. A pair comes next when its rank, all known,
    is ahead of every other's best, that rank with each unknown verdict and hold
    counted as a pick and a hold; so the order is that of the whole table."""

    def __init__(
        self,
        cover: Coverage,
        arms: Sequence[str],
        holds: Mapping[tuple[str, str, str], bool],
        offers: Mapping[str, Sequence[str]] | None = None,
    ) -> None:
        self._cover, self._arms, self._holds = cover, tuple(arms), holds
        combos = enumerate(product(cover.tools, repeat=len(arms)))
        self._left = [(k, c) for k, c in combos if _offered(c, self._arms, offers)]
        self._count = len(self._left)
        self._ranked: list[ToolPair] = []

    def __len__(self) -> int:
        return self._count

    @overload
    def __getitem__(self, i: int) -> ToolPair: ...
    @overload
    def __getitem__(self, i: slice) -> list[ToolPair]: ...
    def __getitem__(self, i: int | slice) -> ToolPair | list[ToolPair]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._count))]
        if i < 0:
            i += self._count
        if not 0 <= i < self._count:
            raise IndexError(i)
        while len(self._ranked) <= i:
            self._ranked.append(self._next())
        return self._ranked[i]

    def _next(self) -> ToolPair:
        while True:
            k, combo = min(self._left, key=lambda kc: self._rank(*kc))
            ask = self._unknown(combo)
            if ask is None:
                self._left.remove((k, combo))
                return self._pair(combo)
            ask()

    def _rank(self, k: int, combo: tuple[Tool, ...]) -> tuple[int, int, int, int, int]:
        """The pair's rank, unknown verdicts and holds counted at their best. A part the
        pair's tools pick up only from a staging rack is covered, but not one either
        arm places from the bare floor; the fewer such parts, the better, between pairs
        otherwise alike (a rack is two boxes: alternating arms matter more)."""
        cover = self._cover
        rows = [[cover.known(p, t) for t in combo] for p in cover.parts]
        # From the bare floor: a pick only from a rack counts as none, unknown as one.
        floor = [
            [
                v is not False and cover.rack_only(p, t) is not True
                for t, v in zip(combo, row, strict=True)
            ]
            for p, row in zip(cover.parts, rows, strict=True)
        ]
        uncovered = sum(all(v is False for v in row) for row in rows)
        racked = sum(not any(f) for f in floor) - uncovered
        either = sum(all(f) for f in floor)
        held = sum(_known_hold(self._holds, (t.spec, a, p)) is not False
                   for a, t in zip(self._arms, combo, strict=True)
                   for p in self._cover.parts)  # fmt: skip
        return (uncovered, -either, -held, racked, k)

    def _unknown(self, combo: tuple[Tool, ...]) -> Callable[[], object] | None:
        """What to ask next to know the pair's rank (the pick verdicts of the cups,
        cheap, before those of other tools; then holds), or None when it is known."""
        cover = self._cover
        tools = sorted(combo, key=lambda t: not isinstance(t, VacuumTool))
        for tool in tools:
            for part in cover.search_order():
                if cover.known(part, tool) is None:
                    return partial(cover.picks, part, tool)
        for arm, tool in zip(self._arms, combo, strict=True):
            for part in cover.parts:
                if _known_hold(self._holds, (tool.spec, arm, part)) is None:
                    return partial(self._holds.__getitem__, (tool.spec, arm, part))
        return None

    def _pair(self, combo: tuple[Tool, ...]) -> ToolPair:
        cover, arms, parts = self._cover, self._arms, self._cover.parts
        uncovered = tuple(p for p in parts if not any(cover.picks(p, t) for t in combo))
        held = sum(self._holds[(t.spec, a, p)] for a, t in zip(arms, combo, strict=True)
                   for p in parts)  # fmt: skip
        either = sum(all(cover.picks(p, t) for t in combo) for p in parts)
        return ToolPair(dict(zip(arms, combo, strict=True)), uncovered, held, either)


def _offered(
    combo: tuple[Tool, ...], arms: tuple[str, ...], offers: Mapping[str, Sequence[str]] | None
) -> bool:
    return offers is None or all(
        t.spec in offers.get(a, (t.spec,)) for a, t in zip(arms, combo, strict=True)
    )


Hold = tuple[str, str, str]  # (tool spec, arm, part)


def _known_hold(holds: Mapping[Hold, bool], key: Hold) -> bool | None:
    """The hold if known without working it out (``LazyHolds``), else None."""
    if worked_out(holds):
        known: bool | None = holds.known(key)
        return known
    return holds[key]


PlanPair = Callable[[Mapping[str, Tool], Termination], Plan | Failure]
"""Plans the arms with one tool per arm (arm → tool) within a termination."""


def plan_tool_pairs(
    pairs: Sequence[ToolPair], cover: Coverage, plan_pair: PlanPair, termination: Termination
) -> Plan | Failure:
    """The plan of the first pair of ``pairs`` that has one, in rounds of growing work
    budgets (``PAIR_BUDGETS``: a round tries again only the pairs the last one cut for
    its budget) within ``termination``'s deadline; the plan says which pair it took and
    why each one before failed. The failure when none has: proven only when every pair
    was."""
    failed: dict[int, Failure] = {}  # pair index → its last failure, the latest last
    for checks in PAIR_BUDGETS:
        for k, pair in enumerate(pairs):
            last = failed.get(k)
            if last is not None and (last.status is not Status.BUDGET or pair.uncovered):
                continue  # proven, or no tool picks a part up: no budget changes that
            if failed and termination.passed():  # the first pair reports its own deadline
                _record(failed, k, failure_of(termination.timeout(_tried(pairs, failed))))
                return _none_planned(pairs, failed)
            if pair.uncovered:
                _record(failed, k, _uncovered(pair, cover))
                continue
            out = _plan_timed(plan_pair, pair, Termination(termination.at_s,
                              termination.timeout_s, checks))  # fmt: skip
            if isinstance(out, Plan):
                return _with_choice(out, pair, pairs, failed)
            _record(failed, k, out)
            if out.status is Status.TIMEOUT:
                return _none_planned(pairs, failed)  # the deadline: no time for the others
        if all(f.status is not Status.BUDGET for f in failed.values()):
            break
    return _none_planned(pairs, failed)


def _plan_timed(plan_pair: PlanPair, pair: ToolPair, budget: Termination) -> Plan | Failure:
    started = time.perf_counter()
    out = plan_pair(pair.tools, budget)
    status = "planned" if isinstance(out, Plan) else out.status.value
    _LOG.debug("tools %s, %d checks: %s in %.1f s", pair.specs, budget.budget_checks, status,
               time.perf_counter() - started)  # fmt: skip
    return out


def _record(failed: dict[int, Failure], k: int, failure: Failure) -> None:
    failed.pop(k, None)
    failed[k] = failure


def _listed(pairs: Sequence[ToolPair], failed: dict[int, Failure]) -> list[tuple[str, Failure]]:
    return [(pairs[k].specs, f) for k, f in failed.items()]


def _tried(pairs: Sequence[ToolPair], failed: dict[int, Failure]) -> str:
    return "; ".join(f"tools {specs}: {_brief(f.summary)}" for specs, f in _listed(pairs, failed))


def _brief(text: str, limit: int = 300) -> str:
    """A pair's cause, cut short: a message lists every pair of the offer."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _uncovered(pair: ToolPair, cover: Coverage) -> Failure:
    """The refusal of a pair that picks up none of its parts ``pair.uncovered``."""
    part = pair.uncovered[0]
    specs = dict.fromkeys(t.spec for t in pair.tools.values())
    whys = [cover.verdicts[(part, spec)] for spec in specs]
    text = f"no tool of the pair picks part {part!r} up: " + "; ".join(v.why for v in whys)
    status = Status.IMPOSSIBLE if all(v.proven for v in whys) else Status.BUDGET
    return Failure(status, text, text, part=part)


def _with_choice(
    plan: Plan, pair: ToolPair, pairs: Sequence[ToolPair], failed: dict[int, Failure]
) -> Plan:
    rejected = tuple((specs, f.status.value, f.summary) for specs, f in _listed(pairs, failed))
    return replace(plan, tool_choice=ToolChoice(pair.specs, rejected))


def _none_planned(pairs: Sequence[ToolPair], failed: dict[int, Failure]) -> Failure:
    """No pair planned: a timeout when the deadline ended it, not proven when some pair
    ended for a budget, else proven for every pair."""
    tried, n_pairs = _listed(pairs, failed), len(pairs)
    lines = "; ".join(f"{specs}: {_brief(f.summary)}" for specs, f in tried)
    last = tried[-1][1]
    if last.status is Status.TIMEOUT:
        earlier = "; ".join(f"{specs}: {_brief(f.summary)}" for specs, f in tried[:-1])
        text = last.text + (f"; before that, with other tools: {earlier}" if earlier else "")
        return Failure(Status.TIMEOUT, text, last.summary, phase=last.phase)
    text = f"none of the {n_pairs} pairs of tools on offer plans the assembly: {lines}"
    if any(f.status is Status.BUDGET for _, f in tried):
        return Failure(Status.BUDGET, f"{text}; not proven impossible", lines,
                       phase="planning both arms")  # fmt: skip
    details = tuple(f"tools {specs}: {f.summary}" for specs, f in tried)
    return Failure(Status.IMPOSSIBLE, text, text, details)
