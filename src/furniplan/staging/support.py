"""What a staged part rests on: within a staging region, wholly on a table's top, or
overhanging the table's edge, its centre of mass and grasp point inside it.

A part lying on a table's top with part of it past the edge stands while its centre
of mass lies over the top: it tips about the edge once tilted by atan(d / h), d how
far inside the edge its centre of mass lies and h how high above the top. Kept at
least ``OVERHANG_INSET_M`` inside (more where the part stands so tall that it would
tip sooner than the staged parts' least angle), a knock does not tip it over; and
with the grasp point as far inside, nor does the cup pressing on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

OVERHANG_INSET_M = 0.10


@dataclass(frozen=True)
class Support:
    """What a staged part must rest on: one of ``boxes`` (k, 4: x0, y0, x1, y1; none:
    anywhere). ``inset`` None: its footprint lies wholly within the box. Else it may
    overhang the box (a table's top), its centre of mass and grasp point ``inset``
    metres inside every edge."""

    boxes: NDArray[np.float64]
    inset: float | None = None

    def overhanging(self, z_com: float, min_tip_deg: float) -> Support:
        """The same boxes, a part may overhang them: its centre of mass ``z_com`` above
        the top kept far enough inside to tip no sooner than ``min_tip_deg``, and
        ``OVERHANG_INSET_M`` at least."""
        inset = max(OVERHANG_INSET_M, z_com * math.tan(math.radians(min_tip_deg)))
        return Support(self.boxes, inset)

    def holds(
        self, t: NDArray[np.float64], grasp_xy: NDArray[np.float64], fp: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """(n,) whether the footprint ``fp`` (part frame turned, its origin the centre
        of mass) moved by each of ``t`` (n, 2), its grasp point at ``grasp_xy`` (n, 2),
        rests on the support."""
        if self.inset is None:
            return within_regions(t, fp, self.boxes)
        a = self.inset
        inner = self.boxes + [a, a, -a, -a]
        point = np.zeros((1, 2))
        return within_regions(t, point, inner) & within_regions(grasp_xy, point, inner)


def within_regions(
    t: NDArray[np.float64], footprint: NDArray[np.float64], boxes: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether ``footprint`` moved by each of ``t`` (n, 2) lies within one of the
    ``boxes`` (m, 4: x0, y0, x1, y1)."""
    lo, hi = (t + footprint.min(axis=0))[:, None], (t + footprint.max(axis=0))[:, None]
    fits = (lo >= boxes[None, :, :2]) & (hi <= boxes[None, :, 2:])
    return np.asarray(fits.all(axis=2).any(axis=1))
