"""The two searches over which part to remove next.

A state is the set of parts still present; an action removes one part. A
``SearchProblem`` says which removals keep the contact rule and which part has
a removal motion in a state; the searches know nothing of geometry.

``iddfs``: the paper's iterative-deepening DFS whose initial and maximum depth
are the number of parts (one depth-limited DFS), no memory between nodes.
``memo_search``: DFS over sets with memoisation: a set proven dead is never
expanded twice (at most 2^n nodes instead of n!), children in the problem's
order, cheap motions (tier 0) before expensive ones (tier 1, ...).
Both skip the removals listed in ``forbidden`` — pairs (state, part): do not
remove ``part`` from ``state``; the two-arm planner adds one when it cannot
place ``part`` onto ``state - {part}`` (the paper's loop back for a new order).

A removal with no motion is a cut; a cut is proven when the problem gives a
reason (``proof``) that no motion exists at all, else it was cut by a sampling
budget. When no sequence is found, both raise ``NoPlanPossible`` (naming the
deepest state reached and why each of its parts cannot leave) only if every
cut was proven, else ``BudgetExhausted`` (what was tried, what the budget cut:
not proven impossible); ``PlanningTimeout`` past the deadline. Contact-rule
cuts and ``forbidden`` pairs are proofs at this level (the two-arm planner
knows whether its own were).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

from furniplan.deadline import deadline_for, timeout_error
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.sequence.moves import Move


class SearchProblem(Protocol):
    parts: tuple[str, ...]
    tiers: int

    def violation(self, remaining: frozenset[str], removed: str) -> str | None:
        """Why ``remaining`` (after removing ``removed``) breaks the contact rule, or None."""
        ...

    def order(self, state: frozenset[str]) -> list[str]:
        """The parts of ``state`` in the order to try them."""
        ...

    def move(self, part: str, state: frozenset[str], tier: int) -> Move | None:
        """A motion taking ``part`` out of ``state`` (others present), or None."""
        ...

    def why_stuck(self, part: str, state: frozenset[str]) -> str:
        """Why ``part`` has no motion out of ``state``."""
        ...

    def proof(self, part: str, state: frozenset[str]) -> str | None:
        """Why no motion at all takes ``part`` out of ``state``, or None when none was
        found only for want of samples (not proven)."""
        ...

    def sampling(self) -> str:
        """The sampled queries made and their budgets, for people ("" if none)."""
        ...

    def interlock(self, state: frozenset[str]) -> str | None:
        """Why none of the parts of ``state`` can start to move alone, shown by probing
        (so more samples will not help), or None."""
        ...


@dataclass(frozen=True, eq=False)
class SearchResult:
    """A full disassembly: (part, move) in removal order, and the nodes expanded."""

    steps: tuple[tuple[str, Move], ...]
    nodes: int


@dataclass
class _Progress:
    deadline: float | None
    timeout_s: float | None
    nodes: int = 0
    deepest: frozenset[str] | None = None
    deepest_removed: tuple[str, ...] = ()
    stack: list[str] = field(default_factory=list)
    attempts: int = 0
    parts_tried: set[str] = field(default_factory=set)
    # (state, part): removals no motion was found for, in the order met.
    cuts: list[tuple[frozenset[str], str]] = field(default_factory=list)

    def visit(self, state: frozenset[str]) -> None:
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise timeout_error(self.timeout_s, self.tried())
        if self.deepest is None or len(state) < len(self.deepest):
            self.deepest = state
            self.deepest_removed = tuple(self.stack)

    def tried(self) -> str:
        """What the search did before time ran out, for the timeout message."""
        removed = len(self.deepest_removed)
        return f"{self.nodes} states of the search expanded, at most {removed} parts removed"

    def move(
        self, problem: SearchProblem, part: str, state: frozenset[str], tier: int
    ) -> Move | None:
        self.attempts += 1
        self.parts_tried.add(part)
        return problem.move(part, state, tier)


def _deadline(timeout_s: float | None) -> float | None:
    return None if timeout_s is None else deadline_for(timeout_s)


Forbidden = frozenset[tuple[frozenset[str], str]]


def memo_search(
    problem: SearchProblem, timeout_s: float | None = None, forbidden: Forbidden = frozenset()
) -> SearchResult:
    """Memoised DFS over sets of remaining parts (see module doc)."""
    prog = _Progress(_deadline(timeout_s), timeout_s)
    dead: set[frozenset[str]] = set()

    def solve(state: frozenset[str]) -> list[tuple[str, Move]] | None:
        if not state:
            return []
        prog.visit(state)
        if state in dead:
            return None
        prog.nodes += 1
        allowed = [
            p
            for p in problem.order(state)
            if (state, p) not in forbidden and problem.violation(state - {p}, p) is None
        ]
        tried: set[str] = set()
        for tier in range(problem.tiers):
            for p in allowed:
                if p in tried:
                    continue
                move = prog.move(problem, p, state, tier)
                if move is None:
                    continue
                tried.add(p)
                prog.stack.append(p)
                rest = solve(state - {p})
                prog.stack.pop()
                if rest is not None:
                    return [(p, move), *rest]
        prog.cuts += [(state, p) for p in allowed if p not in tried]
        dead.add(state)
        return None

    return _run(problem, prog, solve)


def iddfs(
    problem: SearchProblem, timeout_s: float | None = None, forbidden: Forbidden = frozenset()
) -> SearchResult:
    """The paper's IDDFS: depth limit = number of parts from the start, no memory."""
    prog = _Progress(_deadline(timeout_s), timeout_s)

    def dls(state: frozenset[str], depth: int) -> list[tuple[str, Move]] | None:
        if not state:
            return []
        prog.visit(state)
        if depth == 0:
            return None
        prog.nodes += 1
        for p in problem.order(state):
            if (state, p) in forbidden or problem.violation(state - {p}, p) is not None:
                continue
            move = prog.move(problem, p, state, 0)
            if move is None:
                prog.cuts.append((state, p))
                continue
            prog.stack.append(p)
            rest = dls(state - {p}, depth - 1)
            prog.stack.pop()
            if rest is not None:
                return [(p, move), *rest]
        return None

    n = len(problem.parts)

    def deepen(state: frozenset[str]) -> list[tuple[str, Move]] | None:
        for limit in range(n, n + 1):  # the goal lies at depth n and nowhere shallower
            found = dls(state, limit)
            if found is not None:
                return found
        return None

    return _run(problem, prog, deepen)


def _run(problem: SearchProblem, prog: _Progress, solve) -> SearchResult:
    full = frozenset(problem.parts)
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 4 * len(full) + 100))
    try:
        steps = solve(full)
    finally:
        sys.setrecursionlimit(limit)
    if steps is None:
        dead_end = explain_dead_end(problem, prog.deepest or full, prog.deepest_removed)
        unproven = _budget_cuts(problem, prog)
        if unproven:
            raise budget_exhausted(problem, prog, unproven, dead_end)
        raise dead_end
    return SearchResult(tuple(steps), prog.nodes)


def _budget_cuts(problem: SearchProblem, prog: _Progress) -> list[tuple[frozenset[str], str]]:
    """The cuts the problem cannot prove (cut by a sampling budget), each once."""
    out = []
    for state, part in dict.fromkeys(prog.cuts):
        if prog.deadline is not None and time.monotonic() > prog.deadline:
            raise timeout_error(prog.timeout_s, prog.tried())
        if problem.proof(part, state) is None:
            out.append((state, part))
    return out


_LISTED = 4


def budget_exhausted(
    problem: SearchProblem,
    prog: _Progress,
    unproven: Sequence[tuple[frozenset[str], str]],
    dead_end: NoPlanPossible,
) -> BudgetExhausted:
    """``BudgetExhausted`` for a search that found no sequence while some removal was cut
    only by a sampling budget: what was tried, what the budget cut, the deepest state."""
    sampled = problem.sampling()
    tried = (
        f"{_count(prog.nodes, 'state')} of the search expanded; removal motions sought "
        f"{_count(prog.attempts, 'time')}, for {len(prog.parts_tried)} of "
        f"{len(problem.parts)} parts" + (f"; {sampled}" if sampled else "")
    )
    cut = [
        f"{part} with {', '.join(sorted(state - {part})) or 'nothing else'} present"
        for state, part in unproven[:_LISTED]
    ]
    more = len(unproven) - len(cut)
    cut_text = "; ".join(cut) + (f"; and {more} more" if more > 0 else "")
    dead = prog.deepest
    held = problem.interlock(dead) if dead else None
    if held is None or dead is None:
        message = (
            f"no disassembly found within the sampling budget, not proven impossible: "
            f"{_count(len(unproven), 'removal')} cut only because no path was found within "
            f"the budget ({cut_text}); tried: {tried}; deepest state: {dead_end.reason}"
        )
    else:
        removed = prog.deepest_removed
        where = f"after removing {', '.join(removed)}" if removed else "in the full assembly"
        held = f"{where}, the parts left ({', '.join(sorted(dead))}) interlock: {held}"
        message = (
            f"no disassembly found, and more time will not find one: {held}; tried: {tried}; "
            f"deepest state: {dead_end.reason}"
        )
    if dead_end.details:
        message += "\n" + "\n".join(dead_end.details)
    err = BudgetExhausted(message, "planning the sequence", tried)
    err.held = held or ""
    return err


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def explain_dead_end(
    problem: SearchProblem, state: frozenset[str], removed: Sequence[str]
) -> NoPlanPossible:
    """``NoPlanPossible`` for a state where no part can leave: one line per part."""
    details = []
    for p in sorted(state):
        why = problem.violation(state - {p}, p)
        if why is None:
            why = problem.why_stuck(p, state)
            proof = problem.proof(p, state)
            if proof is not None and proof != why:
                why += f"; proven: {proof}"
        details.append(f"{p}: {why}")
    left = ", ".join(sorted(state))
    if removed:
        reason = (
            f"no disassembly found: after removing {', '.join(removed)} "
            f"({len(removed)} of {len(problem.parts)} parts), none of {left} can be removed"
        )
    else:
        reason = f"no disassembly found: no part of the full assembly ({left}) can be removed"
    return NoPlanPossible(reason, tuple(details))
