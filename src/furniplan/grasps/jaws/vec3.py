"""The cross product of 3-vectors without ``np.cross``'s overhead, which is most of
its cost on the single vectors and small batches the jaw grasp search makes.

The same products and differences as ``np.cross``, in the same order, so the
results are the same to the bit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.cross(a, b)`` of (..., 3) arrays (broadcast against each other)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
