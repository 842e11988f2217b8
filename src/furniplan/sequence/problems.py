"""The two search problems: the paper's, and the default one over blocker sets.

Both implement ``search.SearchProblem``; the searches stay free of geometry.
What each counts as proof that a part has no motion (``proof``): with sampled
paths (RRT-Connect), only ``Enclosure``'s closed cavity, since a failed query
only ran out of samples and lines and slides are a few motions of infinitely
many; the paper's strategy also an Alg. 2 goal in collision (its removals end
there); a hand-made table without sampling, its blocked moves (they are all
the motions it has, and blocker sets are exact).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.touching import Touching
from furniplan.motion.part_path import RrtSettings
from furniplan.sequence.caught import Catch
from furniplan.sequence.enclosure import Enclosure
from furniplan.sequence.moves import Move
from furniplan.sequence.removal_rrt import (
    GOAL_IN_COLLISION,
    RRTRemover,
    paper_removal,
    query_budget,
)
from furniplan.sequence.rules import cut_parts, rule_violation
from furniplan.sequence.world import World


class MoveSource(Protocol):
    """What ``DefaultProblem`` needs of a ``MoveLibrary`` (or a hand-made table)."""

    def lines(self, name: str) -> list[Move]: ...

    def floor_blocked(self, name: str) -> list[str]: ...

    def slides(self, name: str) -> list[Move]: ...

    def add(self, move: Move) -> None: ...

    def free_move(
        self, name: str, remaining: frozenset[str], *, slides: bool = True
    ) -> Move | None: ...

    def fewest_blockers(self, name: str, remaining: frozenset[str]) -> int: ...


class StaticMoves:
    """A ``MoveSource`` from a fixed table {part: moves} (no slides of its own)."""

    def __init__(self, table: dict[str, list[Move]], floor: dict[str, list[str]] | None = None):
        self._table = {k: list(v) for k, v in table.items()}
        self._floor = floor or {}

    def lines(self, name: str) -> list[Move]:
        return [m for m in self._table[name] if m.kind == "line"]

    def floor_blocked(self, name: str) -> list[str]:
        return self._floor.get(name, [])

    def slides(self, name: str) -> list[Move]:
        return [m for m in self._table[name] if m.kind == "slide"]

    def add(self, move: Move) -> None:
        self._table[move.part].append(move)

    def free_move(
        self, name: str, remaining: frozenset[str], *, slides: bool = True
    ) -> Move | None:
        order = {"line": 0, "slide": 1, "rrt": 2}
        ok = [m for m in self._table[name] if m.free_in(remaining)]
        ok = [m for m in ok if slides or m.kind != "slide"]
        return min(ok, key=lambda m: order[m.kind]) if ok else None

    def fewest_blockers(self, name: str, remaining: frozenset[str]) -> int:
        counts = [len(m.blockers & remaining) for m in self.lines(name)]
        return min(counts) if counts else len(self._table)


@dataclass(eq=False)
class DefaultProblem:
    """Memoised search over blocker sets: lines and slides (tier 0), then SE(3) RRT (tier 1).

    rule: "connected" or "paper"; ``on_floor`` adds the floor rule.
    centroids: part name -> (3,) centroid, for the "outermost first" order.
    volumes: part name -> volume, m^3.
    enclosure: the proofs that a part is shut in (none without it) when ``rrt`` is set.
    catch: the probes that show the parts of a dead end interlock (none without it).
    """

    parts: tuple[str, ...]
    moves: MoveSource
    graph: Touching
    rule: str
    _: KW_ONLY
    on_floor: Callable[[str], bool] | None = None
    centroids: dict[str, NDArray[np.float64]] | None = None
    volumes: dict[str, float] | None = None
    rrt: RRTRemover | None = None
    enclosure: Enclosure | None = None
    catch: Catch | None = None
    tiers: int = field(init=False)
    _cuts: tuple[frozenset[str], frozenset[str] | None] | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        self.tiers = 2 if self.rrt is not None else 1

    def violation(self, remaining: frozenset[str], removed: str) -> str | None:
        if self.rule == "connected" and len(remaining) > 1:
            # The search asks for every part of one state in turn: the state's
            # articulation points answer them all; only a split is spelled out.
            state = remaining | {removed}
            if self._cuts is None or self._cuts[0] != state:
                self._cuts = (state, cut_parts(state, self.graph))
            cuts = self._cuts[1]
            if cuts is not None and removed not in cuts:
                return None
        return rule_violation(self.rule, remaining, removed, self.graph, self.on_floor)

    def order(self, state: frozenset[str]) -> list[str]:
        """Fewest present blockers first, then highest, then outermost.

        Highest first (centroid height, to the millimetre) makes the assembly
        order bottom-up: each part is placed onto what supports it, and a top
        goes on last, leaving the faces below it free for grippers meanwhile.
        """
        spread = dict.fromkeys(state, 0.0)
        height = dict.fromkeys(state, 0.0)
        if self.centroids is not None:
            names = sorted(state)
            c = np.array([self.centroids[n] for n in names])
            w = np.array([self.volumes[n] if self.volumes else 1.0 for n in names])
            mid = (w[:, None] * c).sum(axis=0) / w.sum()
            spread = {n: float(np.linalg.norm(c[i] - mid)) for i, n in enumerate(names)}
            height = {n: round(float(c[i, 2]), 3) for i, n in enumerate(names)}
        return sorted(
            state,
            key=lambda p: (
                self.moves.fewest_blockers(p, state - {p}),
                -height[p],
                -spread[p],
                p,
            ),
        )

    def move(self, part: str, state: frozenset[str], tier: int) -> Move | None:
        obstacles = state - {part}
        if tier == 0:
            return self.moves.free_move(part, obstacles)
        if self.rrt is None:
            return None
        found = self.rrt.attempt(part, obstacles)
        if found is not None:
            self.moves.add(found)
        return found

    def why_stuck(self, part: str, state: frozenset[str]) -> str:
        obstacles = state - {part}
        blocked = []
        for m in self.moves.lines(part):
            hit = sorted(m.blockers & obstacles)
            blocked.append(f"{m.label} by {', '.join(hit)}")
        text = []
        if blocked:
            text.append(f"blocked along every straight direction: {'; '.join(blocked)}")
        downward = self.moves.floor_blocked(part)
        if downward:
            text.append(f"through the floor along {', '.join(downward)}")
        slides = self.moves.slides(part)
        if slides:
            best = min(slides, key=lambda m: (len(m.blockers & obstacles), m.label))
            by = ", ".join(sorted(best.blockers & obstacles))
            text.append(f"every slide blocked (least: {best.label}, by {by})")
        if self.rrt is not None:
            text.append(self.rrt.why(part, obstacles))
        everyone = sorted(
            set[str]().union(*(m.blockers & obstacles for m in self.moves.lines(part)))
        )
        head = f"cannot leave (blocked by {', '.join(everyone)})" if everyone else "cannot leave"
        return head + ": " + "; ".join(text)

    def proof(self, part: str, state: frozenset[str]) -> str | None:
        if self.rrt is None:
            # Without sampling, the table's moves are every motion there is.
            return self.why_stuck(part, state)
        return None if self.enclosure is None else self.enclosure.proof(part, state - {part})

    def sampling(self) -> str:
        return "" if self.rrt is None else self.rrt.summary()

    def interlock(self, state: frozenset[str]) -> str | None:
        if self.catch is None or len(state) < 2:
            return None
        # Parts kept only by the contact rule first: they are the likeliest to be free.
        order = sorted(state, key=lambda p: (self.violation(state - {p}, p) is None, p))
        directions = {p: [m.direction for m in self.moves.lines(p)] for p in order}
        return self.catch.interlock(state, directions)


@dataclass(eq=False)
class PaperProblem:
    """The paper's problem: paper contact rule, translation-only RRT to the Alg. 2 goal.

    ``on_floor`` adds the floor rule (the first part placed rests on the floor), the one
    addition to the paper's rules: the two arms build up from the floor.
    """

    assembly: Assembly
    world: World
    graph: Touching
    _: KW_ONLY
    resolution_m: float
    time_s: float
    seed: int
    on_floor: Callable[[str], bool] | None = None
    deadline: float | None = None
    enclosure: Enclosure | None = None
    tiers: int = field(default=1, init=False)
    parts: tuple[str, ...] = field(init=False)
    rrt_calls: int = field(default=0, init=False)
    rrt_time_s: float = field(default=0.0, init=False)
    _why: dict[tuple[str, frozenset[str]], str] = field(default_factory=dict, init=False)
    _proven: dict[tuple[str, frozenset[str]], str] = field(default_factory=dict, init=False)

    def __post_init__(self) -> None:
        self.parts = self.assembly.names

    def violation(self, remaining: frozenset[str], removed: str) -> str | None:
        return rule_violation("paper", remaining, removed, self.graph, self.on_floor)

    def order(self, state: frozenset[str]) -> list[str]:
        return [p for p in self.parts if p in state]

    def move(self, part: str, state: frozenset[str], tier: int) -> Move | None:
        obstacles = state - {part}
        self.rrt_calls += 1
        settings = RrtSettings(self.resolution_m, time_s=self.time_s, seed=self.seed,
                               deadline=self.deadline)  # fmt: skip
        move, why, res = paper_removal(self.assembly, self.world, part, obstacles, settings)
        self.rrt_time_s += res.time_s
        if move is None:
            self._why[(part, state)] = why
            if res.status == GOAL_IN_COLLISION:
                # Alg. 1's removal ends at the Alg. 2 goal: one in collision has no path.
                self._proven[(part, state)] = why
        return move

    def why_stuck(self, part: str, state: frozenset[str]) -> str:
        return self._why.get((part, state), "no removal path found")

    def proof(self, part: str, state: frozenset[str]) -> str | None:
        if (part, state) in self._proven:
            return self._proven[(part, state)]
        return None if self.enclosure is None else self.enclosure.proof(part, state - {part})

    def interlock(self, state: frozenset[str]) -> str | None:
        return None

    def sampling(self) -> str:
        return (
            f"{self.rrt_calls} RRT-Connect {'query' if self.rrt_calls == 1 else 'queries'} "
            "(translation only) to the Alg. 2 goal, "
            f"each of at most {query_budget(self.time_s)} validity checks "
            f"(rrt_time_s {self.time_s:g})"
        )
