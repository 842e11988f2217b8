"""Contact rules: which sets of parts may stand as a stage of the assembly.

"paper": after a removal every remaining part touches at least one other
remaining part; ignored when two or fewer remain (paper, first checkpoint).
"connected": the remaining parts form one connected piece, so every stage of
the assembly (read backwards) is one body. Either rule may be combined with the
floor rule: the last part left (the first one placed) rests on the floor.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from furniplan.config import CONTACT_RULES, ContactRule
from furniplan.errors import ConfigError
from furniplan.geometry.touching import Touching


@dataclass(frozen=True, eq=False)
class GivenContact:
    """A contact of a hand-made graph. normal: (3,) unit, from the first part to the second."""

    normal: NDArray[np.float64]


class AdjacencyGraph:
    """A contact graph given as pairs of touching names (for hand-made problems).

    normals: optional {(a, b): (3,) unit normal from a to b}; (b, a) gets its negative.
    """

    def __init__(
        self,
        names: Iterable[str],
        pairs: Iterable[tuple[str, str]],
        normals: dict[tuple[str, str], NDArray[np.float64]] | None = None,
    ) -> None:
        self._adj: dict[str, set[str]] = {n: set() for n in names}
        for a, b in pairs:
            self._adj[a].add(b)
            self._adj[b].add(a)
        self._normals: dict[tuple[str, str], NDArray[np.float64]] = {}
        for (a, b), n in (normals or {}).items():
            v = np.asarray(n, dtype=float) / np.linalg.norm(n)
            self._normals[(a, b)], self._normals[(b, a)] = v, -v

    def neighbours(self, name: str) -> frozenset[str]:
        return frozenset(self._adj[name])

    def touching(self, a: str, b: str) -> bool:
        return b in self._adj[a]

    def contact(self, a: str, b: str) -> GivenContact | None:
        n = self._normals.get((a, b))
        return None if n is None else GivenContact(n)


def components(names: frozenset[str], graph: Touching) -> list[frozenset[str]]:
    """The connected pieces of ``names`` under ``graph``, each restricted to ``names``, sorted."""
    left = set(names)
    pieces: list[frozenset[str]] = []
    while left:
        seed = min(left)
        piece, todo = {seed}, [seed]
        while todo:
            for nb in graph.neighbours(todo.pop()) & left:
                if nb not in piece:
                    piece.add(nb)
                    todo.append(nb)
        left -= piece
        pieces.append(frozenset(piece))
    return sorted(pieces, key=lambda p: (-len(p), min(p)))


def cut_parts(names: frozenset[str], graph: Touching) -> frozenset[str] | None:
    """The parts whose removal splits ``names`` (its articulation points), or None when
    ``names`` is not one connected piece. Tarjan's depth-first search, O(parts + contacts):
    one call answers the connected rule for every removal from ``names``."""
    if not names:
        return frozenset()
    root = min(names)
    adj = {n: sorted(graph.neighbours(n) & names) for n in names}
    depth, low = {root: 0}, {root: 0}
    cuts: set[str] = set()
    root_children = 0
    stack = [(root, iter(adj[root]), "")]
    while stack:
        node, it, parent = stack[-1]
        nxt = next(it, None)
        if nxt is None:
            stack.pop()
            if parent:
                low[parent] = min(low[parent], low[node])
                if parent != root and low[node] >= depth[parent]:
                    cuts.add(parent)
            continue
        if nxt == parent:
            continue
        if nxt in depth:
            low[node] = min(low[node], depth[nxt])
            continue
        depth[nxt] = low[nxt] = depth[node] + 1
        if node == root:
            root_children += 1
        stack.append((nxt, iter(adj[nxt]), node))
    if len(depth) < len(names):
        return None
    if root_children > 1:
        cuts.add(root)
    return frozenset(cuts)


def check_rule(rule: str) -> ContactRule:
    """``rule`` if known; otherwise a ConfigError listing the valid rules."""
    if rule not in CONTACT_RULES:
        raise ConfigError(
            f"unknown contact rule {rule!r}; valid rules are: {', '.join(CONTACT_RULES)}"
        )
    return cast(ContactRule, rule)


def rule_violation(
    rule: str,
    remaining: frozenset[str],
    removed: str,
    graph: Touching,
    on_floor: Callable[[str], bool] | None = None,
) -> str | None:
    """Why ``remaining`` (after removing ``removed``) breaks the rule, or None if it holds.

    ``on_floor(name)``, when given, adds the floor rule: a single remaining part
    must rest on the floor.
    """
    check_rule(rule)
    if on_floor is not None and len(remaining) == 1:
        (last,) = remaining
        if not on_floor(last):
            return (
                f"removing {removed} would leave {last} as the first part placed, "
                "but it does not rest on the floor"
            )
    if rule == "paper":
        if len(remaining) <= 2:
            return None
        lonely = sorted(n for n in remaining if not graph.neighbours(n) & (remaining - {n}))
        if lonely:
            return f"removing {removed} would leave {', '.join(lonely)} touching no other part"
        return None
    pieces = components(remaining, graph)
    if len(pieces) > 1:
        text = " | ".join("{" + ", ".join(sorted(p)) + "}" for p in pieces)
        return f"removing {removed} would split the rest into {text}"
    return None
