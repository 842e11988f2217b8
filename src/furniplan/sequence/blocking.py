"""``MoveLibrary``: per part, its straight and sliding ways out and what blocks each.

Built lazily, once per part, pairwise against every other part, so a search
node only intersects blocker sets with the set of parts still present. Lines
are built long enough to clear the whole assembly's bounds and handed out
trimmed to clear the bounds of the parts still present (a shorter stretch of a
free sweep is free), so a part that leaves last lifts just clear of its own
place instead of travelling the assembly's width. Slides move along a contact
plane until clear of the neighbour, then leave along a straight direction (the
paper's "slid sideways into place" limit). RRT paths found later are added with
``add``.

What depends only on the posed assembly — each part's lines as swept, its slides
for the blockers its lines had when they were asked for, and whether a move's path
is free of each obstacle alone — lives in a ``MoveMemo``, which libraries of the
same posed assembly may share (the planner's ``SequenceMemo``, across the orders
of one plan request). Each library still starts from the moves as swept and
learns blockers as its own search certifies them, so a library sharing a memo
makes the choices a fresh one makes, asking the collision world only what no
library of the memo asked before.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.config import Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.poses import transform_points
from furniplan.sequence.directions import candidate_directions, in_plane
from furniplan.sequence.goals import assembly_direction, clearing_distance
from furniplan.sequence.moves import Move, straight_poses
from furniplan.sequence.world import Contacts, World

_KIND_RANK = {"line": 0, "slide": 1, "rrt": 2}


@dataclass(eq=False)
class MoveMemo:
    """What ``MoveLibrary`` computes that depends only on the posed assembly (its parts,
    collision world, contacts and tolerances), for the libraries of it to share.

    lines: part → its straight moves as swept (blockers before any certification) and
        the labels of its directions into the floor.
    slides: (part, the blockers of its lines when asked) → its slides.
    free_of: (part, its path's poses as bytes) → obstacle → whether ``path_free``
        finds the path free of that obstacle alone.
    lines_built, slides_built: the parts whose lines, and slides, were swept.
    """

    lines: dict[str, tuple[tuple[Move, ...], tuple[str, ...]]] = field(default_factory=dict)
    slides: dict[tuple[str, tuple[frozenset[str], ...]], tuple[Move, ...]] = field(
        default_factory=dict
    )
    free_of: dict[tuple[str, bytes], dict[str, bool]] = field(default_factory=dict)
    lines_built: int = 0
    slides_built: int = 0


class MoveLibrary:
    """Removal moves of every part of one assembly, computed on first use and kept.

    memo: what the sweeps found, shared with other libraries of the same posed
        assembly (None: this library's own).
    """

    def __init__(
        self,
        assembly: Assembly,
        world: World,
        contacts: Contacts,
        tolerances: Tolerances,
        memo: MoveMemo | None = None,
    ) -> None:
        self.assembly = assembly
        self.world = world
        self.contacts = contacts
        self.names = frozenset(assembly.names)
        self.bounds = assembly.bounds
        size = assembly.largest_dimension_m
        # Clear of the assembly by a little, so the finishing path starts in free space.
        self.margin_m = max(5.0 * tolerances.contact_m, 0.02 * size)
        self._slide_margin_m = max(2.0 * tolerances.contact_m, 0.002 * size)
        # Sweeps check at the collision world's step, a fraction of the thinnest part
        # (docs/architecture.md).
        self._step_m = tolerances.motion_step_fraction * min(p.thickness_m for p in assembly.parts)
        self._vertices = {
            p.name: transform_points(p.T_world_part, np.asarray(p.mesh.vertices))
            for p in assembly.parts
        }
        self._directions: dict[str, list[tuple[str, NDArray[np.float64]]]] = {}
        self._lines: dict[str, list[Move]] = {}
        self._floor: dict[str, list[str]] = {}
        self._slides: dict[str, list[Move]] = {}
        self._extra: dict[str, list[Move]] = {n: [] for n in assembly.names}
        self._memo = MoveMemo() if memo is None else memo
        self.lines_time_s = 0.0
        self.slides_time_s = 0.0

    def directions(self, name: str) -> list[tuple[str, NDArray[np.float64]]]:
        """Labelled candidate directions of part ``name``."""
        if name not in self._directions:
            normals = []
            for nb in sorted(self.contacts.neighbours(name)):
                c = self.contacts.contact(name, nb)
                if c is not None and np.linalg.norm(c.normal) > 0.5:
                    normals.append((nb, np.asarray(c.normal, dtype=float)))
            self._directions[name] = candidate_directions(
                assembly_direction(self.assembly, name), self.assembly.part(name).axes, normals
            )
        return self._directions[name]

    def lines(self, name: str) -> list[Move]:
        """Straight moves of ``name`` clear of the assembly, floor-blocked ones left out."""
        if name not in self._lines:
            self._build_lines(name)
        return self._lines[name]

    def floor_blocked(self, name: str) -> list[str]:
        """Labels of the straight directions of ``name`` that would go through the floor."""
        if name not in self._floor:
            self._build_lines(name)
        return self._floor[name]

    def slides(self, name: str) -> list[Move]:
        """Slide-then-leave moves of ``name`` not dominated by a line (built on first call)."""
        if name not in self._slides:
            t = time.perf_counter()
            lines = self.lines(name)
            # Which slides a line dominates depends on the lines' blockers as learnt so far.
            key = (name, tuple(m.blockers for m in lines))
            built = self._memo.slides.get(key)
            if built is None:
                built = tuple(pareto_slides(self.swept_slides(name, lines), lines))
                self._memo.slides[key] = built
                self._memo.slides_built += 1
            self._slides[name] = list(built)
            self.slides_time_s += time.perf_counter() - t
        return self._slides[name]

    def add(self, move: Move) -> None:
        """Keep a move found elsewhere (an RRT path) for reuse."""
        self._extra[move.part].append(move)

    def free_move(
        self, name: str, remaining: frozenset[str], *, slides: bool = True
    ) -> Move | None:
        """The best known move of ``name`` free among ``remaining``: lines first, then shortest.

        The move returned is certified by ``path_free`` against every part of
        ``remaining``; one that fails gains the parts it hits as blockers, and the
        next best is tried.
        """
        while True:
            free = [m for m in self.lines(name) + self._extra[name] if m.free_in(remaining)]
            # Lines ranked and returned as trimmed, certified whole (the same sweep
            # among ``remaining``: past the trimmed end the part is beyond their box).
            trimmed = {m: self._trimmed(m, remaining) for m in free if m.kind == "line"}
            best = _best(free, trimmed)
            if best is None and slides:
                best = _best(m for m in self.slides(name) if m.free_in(remaining))
            if best is None:
                return None
            if self._certify(best, remaining):
                return trimmed.get(best, best)

    def _trimmed(self, line: Move, remaining: frozenset[str]) -> Move:
        """``line`` cut to clear the bounds of ``remaining`` and of its own part."""
        boxes = np.array([self.assembly.part(n).bounds for n in remaining | {line.part}])
        bounds = np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
        dist = clearing_distance(self._vertices[line.part], bounds, line.direction, self.margin_m)
        if dist >= _length(line):
            return line
        return dataclasses.replace(
            line, poses=straight_poses(line.poses[0], [line.direction * dist])
        )

    def _certify(self, move: Move, remaining: frozenset[str]) -> bool:
        """Whether ``move`` passes ``path_free`` among ``remaining``; if not, the parts it
        hits join its blockers (in place of the move in the library) and False.

        Sweeps check at steps of half the thinnest part, so a corner can graze an
        obstacle between two checks; ``path_free`` certifies the stretches between.
        Pairwise results are kept (in the memo, by the path): a move is free among a
        set iff it is free of each, and free among a set only if free of each alone
        (more obstacles never certify more), so the obstacles not yet asked about
        are asked together first, and one by one only when that fails.
        """
        known = self._memo.free_of.setdefault((move.part, move.poses.tobytes()), {})
        todo = sorted(remaining - known.keys() - {move.part})
        if todo:
            if self.world.path_free(move.part, move.poses, todo, floor=False) is None:
                known.update(dict.fromkeys(todo, True))
            else:
                for o in todo:
                    known[o] = self.world.path_free(move.part, move.poses, [o], floor=False) is None
        hit = frozenset(o for o in remaining if not known.get(o, True))
        if not hit:
            return True
        fixed = dataclasses.replace(move, blockers=move.blockers | hit)
        for table in (self._lines, self._slides, self._extra):
            moves = table.get(move.part, [])
            for i, m in enumerate(moves):
                if m is move:
                    moves[i] = fixed
        return False

    def fewest_blockers(self, name: str, remaining: frozenset[str]) -> int:
        """Least number of present parts blocking any straight move of ``name``."""
        counts = [len(m.blockers & remaining) for m in self.lines(name)]
        return min(counts) if counts else len(self.names)

    def _build_lines(self, name: str) -> None:
        known = self._memo.lines.get(name)
        if known is None:
            known = self._sweep_lines(name)
            self._memo.lines[name] = known
            self._memo.lines_built += 1
        self._lines[name] = list(known[0])
        self._floor[name] = list(known[1])

    def _sweep_lines(self, name: str) -> tuple[tuple[Move, ...], tuple[str, ...]]:
        t = time.perf_counter()
        part = self.assembly.part(name)
        others = sorted(self.names - {name})
        lines: list[Move] = []
        floor: list[str] = []
        for label, d in self.directions(name):
            deadline.check(f"straight removals of part {name!r}")
            dist = clearing_distance(self._vertices[name], self.bounds, d, self.margin_m)
            poses = straight_poses(part.T_world_part, [d * dist])
            # A translation's lowest point is at one of its ends.
            if self.world.below_floor(name, poses[-1]):
                floor.append(label)
                continue
            blockers = self.world.blockers_along(name, d, dist, others)
            lines.append(Move(name, "line", label, d, poses, frozenset(blockers)))
        self.lines_time_s += time.perf_counter() - t
        return tuple(lines), tuple(floor)

    def swept_slides(self, name: str, lines: list[Move]) -> list[Move]:
        """Slides of ``name``, leaving out those some line of ``lines`` dominates (blocked
        by a subset of their blockers, so ``pareto_slides`` would drop them): their sweeps stop
        as soon as that shows."""
        part = self.assembly.part(name)
        verts = self._vertices[name]
        others = sorted(self.names - {name})
        seen_first: set[tuple[float, ...]] = set()
        slides: list[Move] = []
        for nb in sorted(self.contacts.neighbours(name)):
            c = self.contacts.contact(name, nb)
            if c is None or np.linalg.norm(c.normal) < 0.5:
                continue
            for t_label, t in in_plane(self.directions(name), c.normal):
                s1 = float((self._vertices[nb] @ t).max() - (verts @ t).min())
                s1 += self._slide_margin_m
                if s1 <= 0.0 or clearing_distance(verts, self.bounds, t, self.margin_m) <= s1:
                    continue  # a straight line along t already covers this
                key = tuple(np.round(np.append(t, s1), 9))
                if key in seen_first:
                    continue
                seen_first.add(key)
                first = straight_poses(part.T_world_part, [t * s1])
                if self.world.below_floor(name, first[-1]):
                    continue
                seg1 = frozenset(self.world.blockers_along(name, t, s1, others))
                if _dominated(seg1, lines):
                    continue
                moved = verts + t * s1
                for d_label, d in self.directions(name):
                    if float(d @ t) < -0.1 or float(d @ t) > 1.0 - 1e-6:
                        continue  # back the way it came, or the same line
                    dist = clearing_distance(moved, self.bounds, d, self.margin_m)
                    poses = straight_poses(part.T_world_part, [t * s1, d * dist])
                    if self.world.below_floor(name, poses[-1]):
                        continue
                    both = self._segment_blockers(
                        name, (poses[1], moved), d * dist, others, seg1, lines
                    )
                    if both is not None:
                        label = f"slide {t_label} along {nb}, then {d_label}"
                        slides.append(Move(name, "slide", label, t, poses, both))
        return slides

    def _segment_blockers(
        self,
        name: str,
        start: tuple[NDArray[np.float64], NDArray[np.float64]],
        offset: NDArray[np.float64],
        others: list[str],
        known: frozenset[str],
        lines: list[Move],
    ) -> frozenset[str] | None:
        """``known`` and the parts that translating ``name`` by ``offset`` (3,) from
        ``start`` (its pose T_from (4, 4) and its vertices there) hits, each tested
        alone, at most a step apart, only where their bounds meet; None once some line
        of ``lines`` is blocked by a subset of them.

        Exact to that step, like the sweeps of lines: a graze between two checks is
        left to ``_certify``, which certifies the move the search picks. (Certifying
        every segment here, with clearance queries along sliding contacts, cost more
        than all the rest of the search.)
        """
        T_from, verts_from = start
        lo, hi = verts_from.min(axis=0), verts_from.max(axis=0)
        length = float(np.linalg.norm(offset))
        hit = set(known)
        for o in others:
            if o in hit:
                continue
            span = _meeting_span(lo, hi, offset, self.assembly.part(o).bounds)
            if span is None:
                continue
            n = max(1, int(np.ceil((span[1] - span[0]) * length / self._step_m)))
            for s in np.linspace(span[0], span[1], n + 1):
                T = np.array(T_from, dtype=float)
                T[:3, 3] += s * offset
                if self.world.penetrates(name, T, [o]):
                    hit.add(o)
                    break
            if o in hit and _dominated(hit, lines):
                return None
        return frozenset(hit)


def _dominated(blockers: set[str] | frozenset[str], lines: list[Move]) -> bool:
    """Whether some line is blocked by a subset of ``blockers`` (never worse than a slide
    with them)."""
    return any(m.blockers <= blockers for m in lines)


def _meeting_span(
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    offset: NDArray[np.float64],
    box: NDArray[np.float64],
) -> tuple[float, float] | None:
    """The range of s in [0, 1] where the box [lo, hi] (3,) moved by s·``offset`` meets
    ``box`` (2, 3) (touching counts), or None."""
    s0, s1 = 0.0, 1.0
    for k in range(3):
        if abs(offset[k]) < 1e-12:
            if lo[k] > box[1, k] or hi[k] < box[0, k]:
                return None
            continue
        a, b = sorted(((box[0, k] - hi[k]) / offset[k], (box[1, k] - lo[k]) / offset[k]))
        s0, s1 = max(s0, a), min(s1, b)
        if s0 > s1:
            return None
    return s0, s1


def _best(moves, run_as: Mapping[Move, Move] | None = None) -> Move | None:
    """The simplest, shortest of ``moves`` (measured as ``run_as`` maps them); of equal
    lengths (to the millimetre) the most upward, as arms place parts from above."""
    run_as = run_as or {}
    best: Move | None = None
    best_key: tuple[int, float, float] | None = None
    for m in moves:
        key = (_KIND_RANK[m.kind], round(_length(run_as.get(m, m)) * 1e3), -float(m.direction[2]))
        if best_key is None or key < best_key:
            best, best_key = m, key
    return best


def _length(move: Move) -> float:
    return float(np.linalg.norm(np.diff(move.poses[:, :3, 3], axis=0), axis=1).sum())


def pareto_slides(slides: list[Move], lines: list[Move]) -> list[Move]:
    """Slides whose blockers no line and no other (kept) slide strictly improves on."""
    kept: list[Move] = []
    pool = sorted(slides, key=lambda m: (len(m.blockers), _length(m)))
    for m in pool:
        if any(o.blockers <= m.blockers for o in lines):
            continue
        if any(o.blockers <= m.blockers for o in kept):
            continue
        kept.append(m)
    return kept
