"""Sampled removal paths: RRT-Connect for one part among the parts still present.

``paper_removal`` is the paper's check (Alg. 1): translation only, from the
final pose to the Alg. 2 goal (raised, if needed, so the part's lowest point is
not below the floor). ``RRTRemover`` is the default planner's last
resort: rotation allowed (SE(3)), to a pose clear of the assembly's bounds,
with results kept: a path free among S is free among any subset of S, and a
failure among S is taken to hold for every superset of S (more obstacles never
open a way out).

Both keep parts above the floor (the paper does not say; a part passing under
the floor is not a removal a robot can make) and verify every path with the
collision world's ``path_free``, which certifies the stretches between OMPL's
checks from clearances: a path that fails it is not accepted, and the query is
planned again at a finer check resolution (OMPL's checks at half the thinnest
part stop tunnelling but let a corner graze an obstacle deeper than the
collision tolerance between two checks). Both also give RRT-Connect lead-ins:
straight moves out of the final pose along the world axes (and the goal
direction), as far as they stay free, as extra start states; a part in an exact
fit (a panel in a groove) otherwise starts in a sliver of free space that
uniform sampling almost never hits.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, InitVar, dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.config import Tolerances
from furniplan.deadline import timeout_error
from furniplan.geometry.assembly import Assembly
from furniplan.motion.ompl_query import seed_for
from furniplan.motion.part_path import CHECKS_PER_RRT_S, RrtQuery, RrtSettings, rrt_connect
from furniplan.motion.result import MotionResult
from furniplan.sequence.goals import assembly_direction, assembly_goal, clearing_distance
from furniplan.sequence.moves import Move
from furniplan.sequence.world import World


def motion_resolution_m(assembly: Assembly, tolerances: Tolerances) -> float:
    """Largest motion between two checks: a fraction of the thinnest part (docs/architecture.md)."""
    return tolerances.motion_step_fraction * min(p.thickness_m for p in assembly.parts)


def part_radius_m(assembly: Assembly, name: str) -> float:
    """Distance of the part's farthest vertex from its origin (its centroid), metres."""
    return float(np.linalg.norm(assembly.part(name).mesh.vertices, axis=1).max())


def workspace(
    assembly: Assembly, name: str, goal_position: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(2, 3) box for the part's origin: the assembly and the goal, padded by the part's size."""
    pad = part_radius_m(assembly, name) + 0.25 * assembly.largest_dimension_m
    b = assembly.bounds
    lo = np.minimum(b[0], goal_position) - pad
    hi = np.maximum(b[1], goal_position) + pad
    lo[2] = 0.0  # a part's centroid below the floor means the part is below it
    return np.array([lo, hi])


def removal_validity(
    assembly: Assembly, world: World, name: str, obstacles: tuple[str, ...]
) -> Callable[[NDArray[np.float64]], bool]:
    """The validity test of ``name``'s pose among ``obstacles``, with the floor.

    Every point of the part lies within its radius of its origin, so an obstacle
    whose bounds that sphere does not reach cannot be hit, and a sphere above the
    floor cannot cross it; most samples of a removal query lie out there, and the
    collision world is asked only about the obstacles within reach.
    """
    radius = part_radius_m(assembly, name)
    r2 = radius * radius
    # Plain floats: a query makes thousands of these tests of a few boxes each.
    boxes = [(o, *np.asarray(assembly.part(o).bounds, dtype=float).tolist()) for o in obstacles]

    def ok(T: NDArray[np.float64]) -> bool:
        x, y, z = T[:3, 3].tolist()
        if z < radius and world.below_floor(name, T):
            return False
        near = []
        for o, lo, hi in boxes:
            # The gap to the box along each axis (lo <= hi: at most one side is positive).
            gx = lo[0] - x if x < lo[0] else (x - hi[0] if x > hi[0] else 0.0)
            gy = lo[1] - y if y < lo[1] else (y - hi[1] if y > hi[1] else 0.0)
            gz = lo[2] - z if z < lo[2] else (z - hi[2] if z > hi[2] else 0.0)
            if gx * gx + gy * gy + gz * gz <= r2:
                near.append(o)
        return not near or not world.penetrates(name, T, near)

    return ok


_AXES = tuple(np.array(v, dtype=float) for v in np.concatenate([np.eye(3), -np.eye(3)]))
GOAL_IN_COLLISION = "Invalid goal"
"""Status of a paper query whose Alg. 2 goal collides (no path can end there)."""
REFINE = (1.0, 0.25)
"""Check resolutions of the attempts at one query, as fractions of the base resolution."""


def lead_ins(
    is_valid: Callable[[NDArray[np.float64]], bool],
    T_start: NDArray[np.float64],
    directions: Sequence[NDArray[np.float64]],
    step_m: float,
    max_m: float,
) -> list[NDArray[np.float64]]:
    """(4, 4) poses reached from ``T_start`` by translating along each unit direction (3,).

    Each goes as far as checks every ``step_m`` stay valid, up to ``max_m``; directions
    blocked within one step give none.
    """
    out = []
    n = max(1, int(np.ceil(max_m / step_m)))
    for d in directions:
        last = None
        for s in np.arange(1, n + 1) * (max_m / n):
            T = np.array(T_start, dtype=float)
            T[:3, 3] += s * np.asarray(d, dtype=float)
            if not is_valid(T):
                break
            last = T
        if last is not None:
            out.append(last)
    return out


@dataclass(frozen=True)
class _Mover:
    """The part ``name`` of ``assembly`` moving among the parts ``obs`` of ``world``."""

    assembly: Assembly
    world: World
    name: str
    obs: tuple[str, ...]


def _checked_rrt(
    mover: _Mover,
    query: RrtQuery,
    settings: RrtSettings,
    lead_directions: Sequence[NDArray[np.float64]],
    lead_m: float,
) -> tuple[MotionResult, bool]:
    """RRT-Connect whose path ``path_free`` accepts, re-planned finer when it does not,
    with lead-ins along ``lead_directions`` up to ``lead_m``.

    Returns the last result (poses None unless accepted) and whether some path
    was found but failed the fine check.
    """
    name, obs = mover.name, mover.obs
    is_valid = removal_validity(mover.assembly, mover.world, name, obs)
    rejected = False
    spent, checks = 0.0, 0
    res = MotionResult(None, "not planned", 0.0, 0, False)
    for k, fraction in enumerate(REFINE):
        if settings.deadline is not None and time.monotonic() > settings.deadline:
            raise timeout_error(tried=f"RRT-Connect for part {name!r}")
        step = fraction * settings.resolution_m
        t0 = time.perf_counter()
        leads = lead_ins(is_valid, query.T_start, lead_directions, step, lead_m)
        lead_time = time.perf_counter() - t0
        res = rrt_connect(
            is_valid,
            replace(query, lead_ins=tuple(leads)),
            replace(settings, resolution_m=step, seed=settings.seed + k),
        )
        spent += res.time_s + lead_time
        checks += res.checks
        if res.q is None:
            break  # no path at this resolution: a finer one finds none sooner
        if mover.world.path_free(name, res.q, obs, floor=True) is None:
            return MotionResult(res.q, res.status, spent, checks, True), rejected
        rejected = True
    return MotionResult(None, res.status, spent, checks, True), rejected


def query_budget(time_s: float) -> int:
    """Validity checks one RRT-Connect query of ``time_s`` may make (as ``rrt_connect``)."""
    return max(1, int(CHECKS_PER_RRT_S * time_s))


def _as_move(name: str, res: MotionResult, label: str, blockers: frozenset[str]) -> Move:
    assert res.q is not None
    chord = res.q[-1, :3, 3] - res.q[0, :3, 3]
    direction = chord / max(float(np.linalg.norm(chord)), 1e-12)
    return Move(name, "rrt", label, direction, res.q, blockers)


def _clear_of_bounds(
    assembly: Assembly, name: str, goal: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(3,) ``goal``, or farther along the ray from the part's centroid through it when the
    part there would still lie within the assembly's bounds (Alg. 2's distance does not
    always clear a wide or L-shaped assembly, and a part left inside is not removed); the
    ray is mirrored up when it points down."""
    part = assembly.part(name)
    verts = part.world_axes_vertices + goal  # the part at its final orientation, at the goal
    b = assembly.bounds
    if np.any(verts.max(axis=0) <= b[0]) or np.any(verts.min(axis=0) >= b[1]):
        return goal
    ray = goal - part.centroid
    ray[2] = abs(ray[2])  # mirrored up, as Alg. 2 mirrors a goal below the floor
    d = ray / max(float(np.linalg.norm(ray)), 1e-12)
    margin = 0.02 * assembly.largest_dimension_m
    return goal + d * clearing_distance(verts, b, d, margin)


def paper_removal(
    assembly: Assembly,
    world: World,
    name: str,
    obstacles: frozenset[str],
    settings: RrtSettings,
) -> tuple[Move | None, str, MotionResult]:
    """Alg. 1: RRT-Connect over the part's position to its Alg. 2 goal, as ``settings``
    say (its seed the search's, made the query's own here; past its deadline it raises
    ``PlanningTimeout``).

    Returns (move or None, a sentence on the outcome, the raw result).
    """
    part = assembly.part(name)
    goal = assembly_goal(assembly, name)
    # The part's lowest point must not end below the floor either.
    goal[2] = max(goal[2], -float(part.world_axes_vertices[:, 2].min()))
    goal = _clear_of_bounds(assembly, name, goal)
    T_goal = part.T_world_part.copy()
    T_goal[:3, 3] = goal
    obs = tuple(sorted(obstacles))
    where = "(" + ", ".join(f"{v:.3f}" for v in goal) + ") m"
    hit = world.colliding_with(name, T_goal, obs)
    if hit:
        # RRT-Connect would wait out its whole time for a free goal sample; say so at once.
        msg = f"the Alg. 2 goal {where} collides with {', '.join(hit)}"
        return None, msg, MotionResult(None, GOAL_IN_COLLISION, 0.0, 0, False)
    T0 = part.T_world_part
    toward = goal - T0[:3, 3]
    res, rejected = _checked_rrt(
        _Mover(assembly, world, name, obs),
        RrtQuery(T0, T_goal, workspace(assembly, name, goal)),
        replace(settings, space="R3", seed=seed_for(settings.seed, "paper", name, *obs)),
        (toward / max(float(np.linalg.norm(toward)), 1e-12), *_AXES),
        2.0 * part_radius_m(assembly, name),
    )  # fmt: skip
    if res.q is not None:
        names = frozenset(assembly.names) - obstacles - {name}
        return _as_move(name, res, "RRT-Connect to the Alg. 2 goal", names), "", res
    if rejected:
        why = f"the RRT paths to the Alg. 2 goal {where} failed the fine collision check"
        return None, why, res
    return (
        None,
        (
            f"RRT-Connect found no path to the Alg. 2 goal {where} in {res.checks} checks "
            f"({res.status.lower()})"
        ),
        res,
    )


@dataclass(frozen=True)
class RrtAnswer:
    """What one SE(3) removal query of a part among a set of obstacles found: the move
    (None: no path), and why none (``RRTRemover.why``'s sentence)."""

    move: Move | None
    why: str = ""


RrtMemo = dict[tuple[str, frozenset[str]], RrtAnswer]
"""The answers of the queries of one posed assembly, by (part, obstacles): a query
is a function of them (its seed is drawn from them, its budget counted in checks)."""


@dataclass(eq=False)
class RRTRemover:
    """SE(3) RRT-Connect removals with monotone reuse of successes and failures.

    memo: the answers of queries already made, by (part, obstacles), shared with the
        removers of other searches of the same posed assembly and options (None: this
        remover's own). The monotone reuse stays this remover's: a search that
        shares the memo asks the queries a fresh one asks, and gets their answers
        without running them again. ``calls`` counts the queries asked (answered from
        the memo or not), ``reused`` those the memo answered, ``time_spent_s`` the
        time of the queries run here.
    """

    assembly: Assembly
    world: World
    tolerances: InitVar[Tolerances]
    _: KW_ONLY
    time_s: float
    seed: int
    margin_m: float
    deadline: float | None = None
    memo: RrtMemo | None = None
    resolution_m: float = field(init=False)
    calls: int = field(default=0, init=False)
    reused: int = field(default=0, init=False)
    time_spent_s: float = field(default=0.0, init=False)
    _failed: dict[str, list[frozenset[str]]] = field(init=False)
    _why: dict[tuple[str, frozenset[str]], str] = field(default_factory=dict, init=False)

    def __post_init__(self, tolerances: Tolerances) -> None:
        self.resolution_m = motion_resolution_m(self.assembly, tolerances)
        self._failed = {n: [] for n in self.assembly.names}

    def goal(self, name: str) -> NDArray[np.float64]:
        """(4, 4) the part at its final orientation, translated clear of the assembly.

        Along the Alg. 2 direction with z mirrored up; clear of the bounds, so
        free of every part.
        """
        part = self.assembly.part(name)
        verts = part.world_axes_vertices + part.centroid
        for d in (assembly_direction(self.assembly, name), np.array([0.0, 0.0, 1.0])):
            d = d.copy()
            d[2] = abs(d[2])
            d /= np.linalg.norm(d)
            T = part.T_world_part.copy()
            T[:3, 3] += d * clearing_distance(verts, self.assembly.bounds, d, self.margin_m)
            if not self.world.below_floor(name, T):
                return T
        return T

    def summary(self) -> str:
        """The queries made and their budget, for people."""
        return (
            f"{self.calls} RRT-Connect {'query' if self.calls == 1 else 'queries'} in SE(3), "
            "each of at most "
            f"{query_budget(self.time_s)} validity checks (rrt_time_s {self.time_s:g})"
        )

    def known_to_fail(self, name: str, obstacles: frozenset[str]) -> bool:
        return any(f <= obstacles for f in self._failed[name])

    def why(self, name: str, obstacles: frozenset[str]) -> str:
        """Why no sampled path of ``name`` among ``obstacles`` is known."""
        for (n, f), text in self._why.items():
            if n == name and f <= obstacles:
                return text
        return "RRT-Connect was not tried"

    def attempt(self, name: str, obstacles: frozenset[str]) -> Move | None:
        """A sampled path of ``name`` out of the assembly among ``obstacles``, or None."""
        if self.known_to_fail(name, obstacles):
            return None
        self.calls += 1
        key = (name, obstacles)
        answer = None if self.memo is None else self.memo.get(key)
        if answer is None:
            answer = self._query(name, obstacles)
            if self.memo is not None:
                self.memo[key] = answer
        else:
            self.reused += 1
        if answer.move is not None:
            return answer.move
        # A budget counted in checks ends the same way on any machine; a query cut by
        # the deadline raised instead, so this failure is safe to reuse. It proves
        # nothing: the search counts it as cut by the budget.
        self._failed[name].append(obstacles)
        self._why[key] = answer.why
        return None

    def _query(self, name: str, obstacles: frozenset[str]) -> RrtAnswer:
        """The query of ``name`` among ``obstacles``, run (past the deadline it raises)."""
        part = self.assembly.part(name)
        T_goal = self.goal(name)
        obs = tuple(sorted(obstacles))
        radius = part_radius_m(self.assembly, name)
        res, rejected = _checked_rrt(
            _Mover(self.assembly, self.world, name, obs),
            RrtQuery(part.T_world_part, T_goal, workspace(self.assembly, name, T_goal[:3, 3])),
            RrtSettings(self.resolution_m, radius_m=radius, time_s=self.time_s,
                        seed=seed_for(self.seed, "se3", name, *obs), deadline=self.deadline),
            _AXES,
            2.0 * radius,
        )  # fmt: skip
        self.time_spent_s += res.time_s
        if res.q is not None:
            blockers = frozenset(self.assembly.names) - obstacles - {name}
            return RrtAnswer(_as_move(name, res, "RRT-Connect in SE(3)", blockers))
        detail = "its paths failed the fine collision check" if rejected else res.status
        return RrtAnswer(
            None,
            f"RRT-Connect in SE(3) found no path among {len(obs)} parts "
            f"in {res.checks} checks ({detail.lower()})",
        )
