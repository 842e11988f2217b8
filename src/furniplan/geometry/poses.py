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


def segment_frame(p0: NDArray[np.float64], p1: NDArray[np.float64]) -> tuple[Pose, float]:
    """The frame of a segment p0 → p1 (3,): z along it, origin at its middle; and its length
    (a segment shorter than 1 µm keeps that much, so z stays defined)."""
    axis = p1 - p0
    length = max(float(np.linalg.norm(axis)), 1e-6)
    # A segment of no length (a pedestal under a base on the floor) stands along z.
    z = axis / length if np.any(axis) else np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = z_frame(z)
    T[:3, 3] = 0.5 * (p0 + p1)
    return T, length


def z_frame(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) a rotation whose z axis is the unit vector ``z`` (its x chosen the same
    way every time)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
