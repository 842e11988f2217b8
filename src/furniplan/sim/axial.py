"""The arm geoms a joint turns about their own axis: a joint housing, a cylinder or
capsule on the joint's axis line, is the same set of points however that joint turns.

Two links of one arm are moved apart by the joints between them (``advance.py``). A
geom of link l on the axis of joint l + 1 (the joint at the start of link l + 1) is
left as it is by that joint: to any geom of a later link it keeps the distance it
would have on link l + 1, so only joints l + 2 onwards can change it. Its replay
bound against the arm's later links counts from link l + 1 (``lifted_links``).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

_ON_AXIS_M = 1e-9  # the geom's axis within this of the joint's axis line
_ROUND = (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER))


def lifted_links(model: mujoco.MjModel, link: NDArray[np.int64]) -> NDArray[np.int64]:
    """(ngeom,) per geom: the link from which the later links of its own arm move it,
    ``link`` (ngeom,: its arm link, 0 for none) but l + 1 for a geom of link l in 1..5
    round about the axis of the hinge of its body's child (see the module)."""
    out = np.asarray(link, dtype=np.int64).copy()
    hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
    child: dict[int, int] = {}  # body → the joint of its one child body hinged to it
    for b in range(1, model.nbody):
        if model.body_jntnum[b] == 1 and int(model.jnt_type[model.body_jntadr[b]]) == hinge:
            parent = int(model.body_parentid[b])
            child[parent] = -1 if parent in child else int(model.body_jntadr[b])
    for g in range(model.ngeom):
        j = child.get(int(model.geom_bodyid[g]), -1)
        if not 1 <= out[g] <= 5 or j < 0 or int(model.geom_type[g]) not in _ROUND:
            continue
        b = int(model.jnt_bodyid[j])
        R = _matrix(model.body_quat[b])
        axis = R @ model.jnt_axis[j]
        axis = axis / np.linalg.norm(axis)
        anchor = model.body_pos[b] + R @ model.jnt_pos[j]
        own = _matrix(model.geom_quat[g])[:, 2]
        off = model.geom_pos[g] - anchor
        if (
            np.linalg.norm(np.cross(own, axis)) <= _ON_AXIS_M
            and np.linalg.norm(off - (off @ axis) * axis) <= _ON_AXIS_M
        ):
            out[g] += 1
    return out


def _matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=np.float64))
    return R.reshape(3, 3)
