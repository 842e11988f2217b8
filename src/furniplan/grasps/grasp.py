"""``Grasp``: how a tool holds a part, in the part's own frame; a search's ranked
``GraspCandidate``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class Grasp:
    """How a tool holds a part.

    T_part_tcp: (4, 4) float, the tool centre point in the part frame. Suction:
        at the cup face, z into the part along the inward face normal. Parallel
        jaws: midway between the pads, x the grasp axis (pad to pad), z the
        approach direction.
    face_index: index into ``Part.planar_faces`` of the face gripped (suction),
        -1 for a parallel grasp.
    width_m: the part's width between the pads (0 for suction).
    """

    T_part_tcp: NDArray[np.float64]
    face_index: int
    width_m: float = 0.0


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One grasp of either tool and how good it is.

    grasp: the grasp (``T_part_tcp`` (4, 4), ``face_index``, ``width_m``).
    score: higher is better (each search ranks its own: ``cup_grasps``, ``antipodal``).
    point: (3,) float, part frame, metres: the cup centre on the face, or the
        jaws' grasp centre.
    """

    grasp: Grasp
    score: float
    point: NDArray[np.float64]
