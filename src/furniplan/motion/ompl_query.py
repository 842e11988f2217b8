"""What every OMPL query of furniplan shares: repeatable seeds, quiet logs, and
RRT-Connect run to a budget of validity checks.

Both planning levels use it: a part leaving the assembly (``motion/part_path.py``,
R3 or SE(3)) and an arm moving in joint space (``motion/joint_path.py``). A
query's budget is counted in validity checks, never in seconds, so the same
seed gives the same answer on any machine and under any load. The wall clock
is only a safety net (a query still running after ``WALL_FACTOR`` times its
nominal seconds), and it and the command's deadline end the query with
``PlanningTimeout``: never with a "no path".
"""

from __future__ import annotations

import contextlib
import time
import zlib
from collections.abc import Iterator
from dataclasses import dataclass

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from furniplan.deadline import timeout_error

WALL_FACTOR = 10.0
"""A query still running after this many times its nominal seconds is stopped."""


def seed_for(seed: int, *keys: str) -> int:
    """A stable OMPL seed (never 0) from ``seed`` and the query's ``keys``.

    Seeding each query from its own key makes its result independent of how
    many queries ran before it.
    """
    text = "\x1f".join((str(seed), *keys)).encode()
    return zlib.crc32(text) % 0x7FFFFFFE + 1


def set_ompl_seed(seed: int) -> None:
    """Seed OMPL's generator of RNG seeds; every planner and sampler made after it is repeatable.

    OMPL logs an error when re-seeded after its first draw, but the new seed
    still takes effect for every RNG created afterwards; that message is muted.
    """
    with quiet():
        ou.RNG.setSeed(int(seed) if seed > 0 else 1)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """OMPL's log muted inside: its progress chatter is of no use to furniplan's user."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        yield
    finally:
        ou.setLogLevel(level)


@dataclass(frozen=True)
class QueryStop:
    """When a query stops: when the validity calls reach ``budget``; with
    ``PlanningTimeout`` past the wall-clock net (``WALL_FACTOR * nominal_s``) or past
    ``deadline`` (a ``time.monotonic()`` value)."""

    budget: int
    nominal_s: float
    deadline: float | None = None


def solve_rrt_connect(
    si: ob.SpaceInformation,
    pdef: ob.ProblemDefinition,
    checks: list[int],
    stop_when: QueryStop,
    range_: float | None = None,
) -> str:
    """Run RRT-Connect on a set-up problem until it finds a path or ``stop_when`` stops
    it (``checks[0]``: the validity calls so far, counted by the caller's checkers).
    Returns OMPL's status text."""
    budget, deadline = stop_when.budget, stop_when.deadline
    planner = og.RRTConnect(si)
    if range_ is not None:
        planner.setRange(range_)
    planner.setProblemDefinition(pdef)
    planner.setup()
    net = time.monotonic() + WALL_FACTOR * stop_when.nominal_s
    stop_at = net if deadline is None else min(net, deadline)
    cut = [False]

    def stop() -> bool:
        if checks[0] >= budget:
            return True
        cut[0] = time.monotonic() > stop_at
        return cut[0]

    status = planner.solve(ob.PlannerTerminationCondition(stop))
    # Past the deadline the checkers refuse every state unchecked (even the start, which
    # ends the query without consulting ``stop``): no answer then is a timeout.
    late = deadline is not None and time.monotonic() > deadline
    if not pdef.hasExactSolution() and (cut[0] or late):
        raise timeout_error(tried=f"an RRT-Connect query stopped after {checks[0]} checks")
    return str(status)
