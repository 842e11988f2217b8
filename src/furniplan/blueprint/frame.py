"""The paper's world frame: z up, centred on x = y = 0, resting on z = 0."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import BlueprintError

# Rotations taking the file's up axis to +z (right-handed, so nothing is mirrored).
UP_ROTATIONS = {
    "z": np.eye(3),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),  # +90 deg about x
    "x": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),  # -90 deg about y
}
UP_OPTIONS = tuple(UP_ROTATIONS)


def check_up(up: str) -> str:
    """``up`` if it is one of ``UP_OPTIONS``, else ``BlueprintError`` listing them."""
    if up not in UP_ROTATIONS:
        raise BlueprintError(f"unknown up axis {up!r}; use one of: {', '.join(UP_OPTIONS)}.")
    return up


def world_from_cad(cad_points: NDArray[np.float64], scale_m: float, up: str) -> NDArray[np.float64]:
    """``T_world_cad`` (4, 4): scale to metres, turn ``up`` to +z, centre and put on the floor.

    cad_points: (n, 3) float, every vertex of the assembly in file coordinates.
    """
    linear = UP_ROTATIONS[check_up(up)] * scale_m
    turned = cad_points @ linear.T
    low, high = turned.min(axis=0), turned.max(axis=0)
    T = np.eye(4)
    T[:3, :3] = linear
    T[:3, 3] = [-(low[0] + high[0]) / 2.0, -(low[1] + high[1]) / 2.0, -low[2]]
    return T
