"""The one result every motion query returns, for an arm or for a part."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class MotionResult:
    """A planned motion, or why there is none.

    q: the states from start to goal, or None: (k, 6) joint angles for an arm
        (joint-space straight lines between them), (k, 4, 4) ``T_world_part``
        for a part.
    status: "direct" (the straight motion was free), "rrt", or OMPL's status
        when no path was found ("Timeout" when the check budget ran out, ...).
    time_s: wall time (measured, never a budget); checks: validity calls;
    rrt: whether RRT-Connect was run.
    """

    q: NDArray[np.float64] | None
    status: str
    time_s: float
    checks: int
    rrt: bool

    @property
    def found(self) -> bool:
        return self.q is not None
