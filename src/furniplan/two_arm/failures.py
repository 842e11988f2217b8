"""Failures of the two-arm planning as typed values: what failed (the part, the arm,
the step) and why, in fields. Messages are made from those fields; what to try next
is decided from them, never from a message's text.

``PlacementFailed``: one placement found no motion (``placement.place_part``).
``StepFailed``: step ``index`` of an attempt failed (a placement, or no grasp).
A part that finds no place to wait on the floor is ``staging_failure.StagingFailed``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class PlacementFailed(Exception):
    """Placing one part failed; ``cause`` says why. ``budget``: some choice failed only
    because a joint-space search ran out of its budget (so the failure is not proven).
    ``other_arm``: the other (holding) arm may be what is in the way; False when every
    choice failed in the same way without it (so moving its grip cannot help)."""

    def __init__(self, cause: str, budget: bool = False, other_arm: bool = True) -> None:
        self.cause = cause
        self.budget = budget
        self.other_arm = other_arm
        super().__init__(cause)


class StepFailed(Exception):
    """Step ``index`` (``part`` by ``arm``) failed for ``cause``; ``budget``,
    ``other_arm``: see ``PlacementFailed``. ``holder``: (arm, q) of the arm holding
    the part placed before, where it stood, if one did."""

    def __init__(
        self,
        index: int,
        part: str,
        arm: str,
        cause: str,
        budget: bool = False,
        other_arm: bool = True,
    ) -> None:
        self.index, self.part, self.arm, self.cause = index, part, arm, cause
        self.budget = budget
        self.other_arm = other_arm  # the holding arm may be in the way
        self.holder: tuple[str, NDArray[np.float64]] | None = None  # (arm, q) holding
        super().__init__(cause)
