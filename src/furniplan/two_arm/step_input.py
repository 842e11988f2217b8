"""``StepInput``: one step of an attempt, as its placement is asked for."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan.grasps.grasp import Grasp
from furniplan.two_arm.arm_state import ArmState

if TYPE_CHECKING:
    from furniplan.two_arm.next_arm import NextArm
    from furniplan.two_arm.tool_changes import Change


@dataclass(frozen=True, eq=False)
class StepInput:
    """Placing part ``part`` (step ``index``) by ``arm`` with ``grasp``.

    T_world_staged: (4, 4) float, where the part waits.
    states: both arms at the step's start (arm name → state).
    placed: the parts home, name → final pose (4, 4); waiting: the parts staged,
        name → staged pose, ``part`` among them.
    t0: when the step starts, seconds.
    next_part: the part placed next (None: this is the last step).
    regrasp: the holding arm must move its grip to a placed part after this step.
    next_arm: the other arm's ways of bringing ``next_part`` home (None for the last).
    ways: this arm's own ways of bringing ``part`` home, which a hold the other arm
        takes first keeps clear of (None: not known).
    change: the placing arm's tool change before it fetches the part
        (``tool_changes.py``), or None.
    """

    index: int
    part: str
    arm: str
    grasp: Grasp
    T_world_staged: NDArray[np.float64]
    states: Mapping[str, ArmState]
    placed: Mapping[str, NDArray[np.float64]]
    waiting: Mapping[str, NDArray[np.float64]]
    t0: float
    next_part: str | None = None
    regrasp: bool = False
    next_arm: NextArm | None = None
    ways: NextArm | None = None
    change: Change | None = None

    @property
    def last(self) -> bool:
        return self.next_part is None
