"""4x4 homogeneous poses. ``T_a_b`` maps coordinates in frame b into frame a."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Pose = NDArray[np.float64]  # (4, 4)


def make_pose(rotation: NDArray[np.float64] | None = None, translation=None) -> Pose:
    """Pose from a (3, 3) rotation and a (3,) translation (either may be omitted)."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def translation_pose(offset) -> Pose:
    """Pure translation by the (3,) ``offset``."""
    return make_pose(translation=np.asarray(offset, dtype=float))


def invert(T: Pose) -> Pose:
    """Inverse of a rigid pose."""
    R = T[:3, :3]
    return make_pose(R.T, -R.T @ T[:3, 3])


def transform_points(T: Pose, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Apply pose ``T`` to (n, 3) points."""
    return points @ T[:3, :3].T + T[:3, 3]
