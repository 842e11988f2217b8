"""Whether a step's partial assembly stays put: under gravity and the step's insertion
push, with the part a holding arm grips fixed (or none), at the plan's friction.

The quick quasi-static screen of ``furniplan.statics`` decides while planning; the
chosen steps are confirmed once in MuJoCo on the final plan (``confirm.py``).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from furniplan.assembly.caches import PlanCaches
from furniplan.assembly.problem import Problem
from furniplan.statics import Stage, Verdict, check_stage, insertion_push


def push_direction(problem: Problem, part: str) -> NDArray[np.float64] | None:
    """(3,) unit vector: the last direction part ``part`` moves in along its finishing
    path, into the assembly; None when its path ends without moving."""
    path = problem.sequence.finishing_path(part)
    for k in range(len(path) - 1, 0, -1):
        d = path[k][:3, 3] - path[k - 1][:3, 3]
        norm = float(np.linalg.norm(d))
        if norm > 1e-9:
            return d / norm
    return None


def steady(
    problem: Problem,
    caches: PlanCaches,
    placed: Iterable[str],
    held: str | None,
    inserted: str | None,
) -> Verdict:
    """Whether the parts ``placed`` stay put while ``inserted`` (None: nothing) comes
    home, with part ``held`` (None: no part) gripped by a holding arm."""
    present = frozenset(placed)
    fixed = frozenset() if held is None else frozenset({held})
    key = (present, fixed, inserted)
    known = caches.steady.get(key)
    if known is None:
        loads: tuple = ()
        direction = None if inserted is None else push_direction(problem, inserted)
        if inserted is not None and direction is not None:
            loads = insertion_push(
                problem.statics, inserted, present, direction, problem.config.insert_push_n
            )
        stage = Stage(present, fixed & present, tuple(ld for ld in loads if ld.part in present))
        known = caches.steady[key] = check_stage(problem.statics, stage, problem.config.friction)
    return known
