"""How high an arm's moving shapes are above the floor, compiled: the floor test
of every configuration an arm's path is checked at, without the small numpy
arrays that cost more than its arithmetic. Computed as the numpy form did,
operation for operation, so the heights are the same to the bit."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def floor_clearance(T, idx, sizes, floor_z):  # pragma: no cover - compiled
    """(len(idx),) the height above ``floor_z`` of the lowest point of each shape
    ``idx`` posed T (n, 4, 4). sizes: per shape its radius, half length, whether
    it is a capsule, whether a box, and a box's half extents (n, 3)."""
    radius, half, capsule, box, half_extents = sizes
    out = np.empty(len(idx))
    for n in range(len(idx)):
        i = idx[n]
        if box[i]:
            # A box's lowest point: centre z minus sum_k |R[2, k]| h_k.
            s = abs(T[i, 2, 0]) * half_extents[i, 0] + abs(T[i, 2, 1]) * half_extents[i, 1]
            low = T[i, 2, 3] - (s + abs(T[i, 2, 2]) * half_extents[i, 2])
        else:
            uz = abs(T[i, 2, 2])
            side = radius[i] if capsule[i] else radius[i] * np.sqrt(max(0.0, 1.0 - uz * uz))
            low = T[i, 2, 3] - half[i] * uz - side
        out[n] = low - floor_z
    return out
