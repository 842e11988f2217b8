"""``ArmState``: one arm at one moment of a plan."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class ArmState:
    """One arm at one moment: its configuration q (6,) and the part it holds, if any.

    holding: (part name, T_tcp_part (4, 4)) or None.
    grip_m: the width of the part its jaws last closed on (0: suction, or none yet).
    """

    q: NDArray[np.float64]
    holding: tuple[str, NDArray[np.float64]] | None = None
    grip_m: float = 0.0
