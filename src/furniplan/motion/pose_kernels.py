"""Forward kinematics of an arm's shapes, compiled: the DH frames at a
configuration and the world poses of the primitives moving with them."""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.primitives import (
    mul4,
)


@njit(cache=True)
def shape_poses(q, C, T_base, frame, T_link, out, flange):  # pragma: no cover - compiled
    """Write the world poses of an arm's shapes at q (6,) into out (s, 4, 4), and
    the flange's into flange (4, 4).

    C: (6, 4, 4) constant DH parts; T_base: (4, 4); frame: (s,) DH frame each
    shape moves with (-1: fixed in the world, T_link is then its world pose);
    T_link: (s, 4, 4)."""
    frames = np.empty((7, 4, 4))
    pose_frames(q, C, T_base, frame, T_link, out, frames)
    flange[:, :] = frames[6]


@njit(cache=True)
def pose_frames(q, C, T_base, frame, T_link, out, frames):  # pragma: no cover - compiled
    """DH frames 0..6 at q into frames (7, 4, 4), the shapes' world poses into out."""
    frames[0] = T_base
    link = np.zeros((4, 4))
    for k in range(6):
        c, s = np.cos(q[k]), np.sin(q[k])
        for j in range(4):
            link[0, j] = c * C[k, 0, j] - s * C[k, 1, j]
            link[1, j] = s * C[k, 0, j] + c * C[k, 1, j]
            link[2, j] = C[k, 2, j]
            link[3, j] = C[k, 3, j]
        mul4(frames[k], link, frames[k + 1])
    for i in range(len(frame)):
        if frame[i] < 0:
            out[i] = T_link[i]
        else:
            mul4(frames[frame[i]], T_link[i], out[i])
