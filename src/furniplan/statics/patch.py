"""``Patch``: one planar region where two bodies touch, with its normal."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from furniplan.statics.polygons import plane_axes

PatchKind = Literal["face", "edge", "floor", "overlap"]


@dataclass(frozen=True, eq=False)
class Patch:
    """Where two bodies touch: a planar convex region and its normal.

    a, b: the two bodies, part names; ``a`` is None for the floor.
    points: (k, 3) float, metres, world frame: the corners of the region's convex hull
        (k = 2 for a line contact, 1 for a point).
    normal: (3,) float, unit, from a towards b: a pushes b along it.
    area_m2: the area in contact (0 for a line or a point).
    centroid: (3,) float, metres: the area centroid of the region.
    kind: "face" (faces facing), "edge" (touching where no faces face), "floor", or
        "overlap" (interpenetration in the model; see ``statics.overlap``).
    frictional: whether friction acts on it (see the module docstring).
    """

    a: str | None
    b: str
    points: NDArray[np.float64]
    normal: NDArray[np.float64]
    area_m2: float
    centroid: NDArray[np.float64]
    kind: PatchKind
    frictional: bool = True

    @cached_property
    def tangents(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Two unit vectors (3,) across the normal: the patch's plane."""
        return plane_axes(self.normal)

    @property
    def bilateral(self) -> bool:
        """Whether it resists both ways along its normal (an overlap joint)."""
        return self.kind == "overlap"

    def normal_out_of(self, part: str) -> NDArray[np.float64]:
        """(3,) the unit normal pointing out of ``part`` (one of its two bodies)."""
        return self.normal if part == self.a else -self.normal
