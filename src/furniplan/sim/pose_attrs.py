"""Poses written into MJCF: 4x4 matrices as ``pos``/``quat`` attributes (quaternions wxyz)."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray


def mat_to_quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4,) wxyz quaternion of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def rz(theta: float) -> NDArray[np.float64]:
    """(4, 4) turn by ``theta`` about z."""
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def fmt(values) -> str:  # type: ignore[no-untyped-def]
    return " ".join(f"{float(v):.10g}" for v in np.ravel(values))


def pose_attrs(T: NDArray[np.float64]) -> str:
    return f'pos="{fmt(T[:3, 3])}" quat="{fmt(mat_to_quat(T[:3, :3]))}"'
