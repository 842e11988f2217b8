"""Joint-space motions of one arm: a straight joint segment if it is free, else
OMPL's RRT-Connect in the six joint angles, then path simplification.

The state space is ``RealVectorStateSpace(6)`` bounded by the joint limits
(narrowed to a window around start and goal: a full turn either side, so the
search does not wander into equivalent wrapped configurations). Motions are
checked at ``resolution_rad`` in the Euclidean joint distance; the caller
derives it from the arm's displacement bound (``sum_i |dq_i| R_i <=
|dq| |R|``), so no point of the arm moves more than its step between two
checks.

RRT-Connect checks its edges lazily: while it grows its trees and shortcuts its
path, ``LAZY_FACTOR`` times more coarsely (most edges end in the trees, never in
the path); the shortened path is then checked at ``resolution_rad`` in one
batch. When it collides, the trees' path is checked likewise and, if free,
shortened again in full; if not, it is thrown away and the query run again with
every edge checked in full, from the same seed. So every path returned is
certified at ``resolution_rad`` and the answer stays repeatable.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og

from furniplan import deadline
from furniplan.motion.ompl_query import QueryStop, quiet, set_ompl_seed, solve_rrt_connect
from furniplan.motion.result import MotionResult

JointCheck = Callable[[NDArray[np.float64]], bool]
"""Whether a configuration (6,) is free; a scene (``ArmScene``) also checks batches."""


@runtime_checkable
class BatchCheck(Protocol):
    def first_invalid(self, qs: NDArray[np.float64], order: NDArray[np.int64]) -> int: ...


def first_invalid(valid: JointCheck, qs: NDArray[np.float64], order: NDArray[np.int64]) -> int:
    """Position in ``order`` of the first configuration of qs (n, 6) that ``valid``
    refuses, or -1: in one batched call when ``valid`` is a scene."""
    # ``isinstance(valid, BatchCheck)`` as typing answers it, without its structural check.
    batch = getattr(valid, "first_invalid", None)
    if batch is not None:
        return int(batch(qs, order))
    for step, i in enumerate(order.tolist()):
        if not valid(qs[i]):
            return step
    return -1


_WINDOW_RAD = np.pi

CHECKS_PER_RRT_S = 2000
"""Validity checks one second of ``rrt_time_s`` buys: RRT-Connect stops after
``CHECKS_PER_RRT_S * time_s`` checks (about a second each on one core)."""


LAZY_FACTOR = 4
"""RRT-Connect first grows its trees and shortcuts its path with edges checked this
many times more coarsely than the motion resolution (each edge's end always
checked): most edges end in the trees, never in the path. The path found is then
checked at the full resolution in one batch."""

_CHUNK = 16
"""Configurations of a segment checked in one batch between two looks at ``stop``."""


def segment_free(
    valid: JointCheck,
    q_a: NDArray[np.float64],
    q_b: NDArray[np.float64],
    resolution_rad: float,
    stop: Callable[[], bool] | None = None,
) -> tuple[bool, int]:
    """Whether the straight joint segment q_a -> q_b is free, checked at most
    ``resolution_rad`` apart (q_a itself not checked), in bisection order so a
    blocked segment fails early. Returns (free, checks made).

    stop: looked at between batches of ``_CHUNK`` configurations; when it says
    true the segment is reported not free, unchecked. Only for a caller that
    concludes nothing from that answer (OMPL, whose query the deadline then cuts)."""
    n = max(1, int(np.ceil(float(np.linalg.norm(q_b - q_a)) / resolution_rad)))
    order = bisection_order(n)
    qs = q_a + (q_b - q_a) * (np.arange(n + 1) / n)[:, None]
    if stop is None:
        first = first_invalid(valid, qs, order)
        return first < 0, len(order) if first < 0 else first + 1
    for lo in range(0, len(order), _CHUNK):
        if stop():
            return False, lo
        first = first_invalid(valid, qs, order[lo : lo + _CHUNK])
        if first >= 0:
            return False, lo + first + 1
    return True, len(order)


def path_states(q: NDArray[np.float64], resolution_rad: float) -> NDArray[np.float64]:
    """(m, 6) states of the polyline through q (k, 6), at most ``resolution_rad``
    apart along each edge (q[0] left out, every other waypoint in)."""
    pieces = []
    for a, b in zip(q[:-1], q[1:], strict=True):
        n = max(1, int(np.ceil(float(np.linalg.norm(b - a)) / resolution_rad)))
        pieces.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(pieces) if pieces else q[:0]


@lru_cache(maxsize=512)
def bisection_order(n: int) -> NDArray[np.int64]:
    """Indices 1..n, the end first, then midpoints of ever finer halvings."""
    out = [n]
    seen = {0, n}
    queue = [(0, n)]
    while queue:
        nxt = []
        for lo, hi in queue:
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            if mid not in seen:
                seen.add(mid)
                out.append(mid)
            nxt += [(lo, mid), (mid, hi)]
        queue = nxt
    order = np.array(out, dtype=np.int64)
    order.setflags(write=False)
    return order


@dataclass(frozen=True)
class JointSearch:
    """How a joint-space query searches: checks ``resolution_rad`` apart; ``time_s``
    the budget, as ``CHECKS_PER_RRT_S * time_s`` validity checks for each of its passes
    (the lazy one, and a full one when the lazy path collides); ``seed`` OMPL's seed
    (non-zero), set just before the query so the result does not depend on earlier
    queries."""

    resolution_rad: float
    time_s: float
    seed: int


def plan_joint_path(
    valid: JointCheck,
    q_start: NDArray[np.float64],
    q_goal: NDArray[np.float64],
    limits: tuple[NDArray[np.float64], NDArray[np.float64]],
    search: JointSearch,
) -> MotionResult:
    """A free joint path from ``q_start`` to ``q_goal`` (both (6,), valid), within the
    (6,) joint ``limits`` (lower, upper)."""
    t0 = time.perf_counter()
    q_start = np.asarray(q_start, dtype=float)
    q_goal = np.asarray(q_goal, dtype=float)
    for q_end, what in ((q_start, "Invalid start"), (q_goal, "Invalid goal")):
        if not valid(q_end):
            return MotionResult(None, what, time.perf_counter() - t0, 1, False)
    free, checks = segment_free(valid, q_start, q_goal, search.resolution_rad)
    if free:
        path = np.stack([q_start, q_goal])
        return MotionResult(path, "direct", time.perf_counter() - t0, checks, False)
    with quiet():
        query = _JointQuery(valid, q_start, q_goal, *limits, search.resolution_rad,
                            search.time_s, search.seed)  # fmt: skip
        q, status, more = _rrt(query)
    return MotionResult(q, status, time.perf_counter() - t0, checks + more, True)


class _BatchedMotions(ob.MotionValidator):
    """OMPL's motion check as one batched call: every state of the straight joint
    segment ``resolution_rad`` apart (the start left out), in bisection order. The
    resolution is set per pass: coarse while a lazy search grows, full otherwise."""

    def __init__(
        self, si: ob.SpaceInformation, valid: JointCheck, resolution_rad: float, checks: list
    ) -> None:
        super().__init__(si)
        self._valid, self.resolution_rad, self._checks = valid, resolution_rad, checks
        self._a, self._b = np.empty(6), np.empty(6)

    def checkMotion(self, s1, s2, *_) -> bool:  # noqa: N802 - OMPL's name
        # Past the command's deadline nothing more is checked: the query's termination
        # condition cuts it next and the answer is a timeout, never a proof.
        if deadline.passed():
            return False
        for i in range(6):
            self._a[i] = s1[i]
            self._b[i] = s2[i]
        free, made = segment_free(
            self._valid, self._a, self._b, self.resolution_rad, deadline.passed
        )
        self._checks[0] += made
        return free


@dataclass(frozen=True)
class _JointQuery:
    """One joint-space query, as both passes of ``_rrt`` see it (see ``plan_joint_path``)."""

    valid: JointCheck
    q_start: NDArray[np.float64]
    q_goal: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    resolution_rad: float
    time_s: float
    seed: int


def _rrt(query: _JointQuery) -> tuple[NDArray[np.float64] | None, str, int]:
    """RRT-Connect from q_start to q_goal: first lazily (``LAZY_FACTOR``), then, only
    when the lazy trees' path collides at ``resolution_rad``, again with every edge
    checked in full, from the same seed and with a budget of its own (so the answer is
    then the one of a search that was never lazy). Returns (path or None, status,
    checks)."""
    budget = max(1, int(CHECKS_PER_RRT_S * query.time_s))
    checks = [0]
    found = _search(query, LAZY_FACTOR, budget, checks)
    if found is not None:
        return found[0], found[1], checks[0]
    full = _search(query, 1, checks[0] + budget, checks)
    assert full is not None  # a search checked in full is never refused afterwards
    return full[0], full[1], checks[0]


def _search(
    query: _JointQuery, coarseness: int, budget: int, checks: list[int]
) -> tuple[NDArray[np.float64] | None, str] | None:
    """One RRT-Connect query, its edges checked ``coarseness`` times more coarsely
    than ``resolution_rad`` while it grows and shortcuts, until ``checks[0]`` reaches
    ``budget``. Returns (simplified path or None, status), the path certified at
    ``resolution_rad``; None when a lazy search's (coarseness > 1) tree path collides
    there."""
    valid, q_start, q_goal = query.valid, query.q_start, query.q_goal
    resolution_rad = query.resolution_rad
    set_ompl_seed(query.seed)
    lo = np.maximum(query.lower, np.minimum(q_start, q_goal) - _WINDOW_RAD)
    hi = np.minimum(query.upper, np.maximum(q_start, q_goal) + _WINDOW_RAD)
    si, pdef, motions = _problem(query, lo, hi, checks)
    motions.resolution_rad = coarseness * resolution_rad
    command = deadline.current()
    stop = QueryStop(budget, query.time_s, None if command is None else command.at_s)
    status = solve_rrt_connect(
        si, pdef, checks, stop, range_=max(0.5, 0.1 * float(np.linalg.norm(hi - lo)))
    )
    if not pdef.hasExactSolution():
        return None, status
    path = pdef.getSolutionPath()
    grown = og.PathGeometric(path)
    q = _simplified(si, path, q_start, q_goal)
    if coarseness == 1 or _certified(valid, q, resolution_rad, checks):
        return q, "rrt"
    # A lazy edge of the shortened path collides: when the tree's own path is free, it
    # is shortened again in full; else the lazy search is refused.
    if not _certified(valid, _waypoints(grown), resolution_rad, checks):
        return None
    motions.resolution_rad = resolution_rad
    return _simplified(si, grown, q_start, q_goal), "rrt"


def _certified(
    valid: JointCheck, q: NDArray[np.float64], resolution_rad: float, checks: list[int]
) -> bool:
    """Whether the polyline through q (k, 6) is free at ``resolution_rad``: every state
    in one batched call, in bisection order (q[0] taken as checked)."""
    states = np.concatenate([q[:1], path_states(q, resolution_rad)])
    order = bisection_order(len(states) - 1)
    first = first_invalid(valid, states, order)
    checks[0] += len(order) if first < 0 else first + 1
    return first < 0


def _problem(
    query: _JointQuery, lo: NDArray[np.float64], hi: NDArray[np.float64], checks: list[int]
) -> tuple[ob.SpaceInformation, ob.ProblemDefinition, _BatchedMotions]:
    """The query set up for OMPL: the joint box lo..hi (6,), the state and motion
    checks (counting into ``checks[0]``), start and goal."""
    valid, resolution_rad = query.valid, query.resolution_rad
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i in range(6):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    buf = np.empty(6)

    def is_valid(state) -> bool:
        if deadline.passed():  # as in checkMotion: the query is cut next
            return False
        checks[0] += 1
        for i in range(6):
            buf[i] = state[i]
        return bool(valid(buf.copy()))

    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(is_valid)
    si.setStateValidityCheckingResolution(min(resolution_rad / space.getMaximumExtent(), 1.0))
    motions = _BatchedMotions(si, valid, resolution_rad, checks)
    si.setMotionValidator(motions)
    si.setup()
    start, goal = space.allocState(), space.allocState()
    for i in range(6):
        start[i] = float(query.q_start[i])
        goal[i] = float(query.q_goal[i])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    return si, pdef, motions


def _simplified(
    si: ob.SpaceInformation,
    path: og.PathGeometric,
    q_start: NDArray[np.float64],
    q_goal: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(k, 6) waypoints of ``path`` shortened (in place) by OMPL's simplifier."""
    # Deterministic simplification (a time-limited one would depend on the machine's speed).
    simplifier = og.PathSimplifier(si)
    simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path)
    simplifier.collapseCloseVertices(path)
    q = _waypoints(path)
    q[0], q[-1] = q_start, q_goal
    return q


def _waypoints(path: og.PathGeometric) -> NDArray[np.float64]:
    """(k, 6) states of an OMPL path."""
    return np.array([[path.getState(k)[i] for i in range(6)] for k in range(path.getStateCount())])
