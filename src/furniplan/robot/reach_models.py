"""Reach without planning: whether an arm at a base brings its tool to given poses or
points, and which UR models (``arm.py``'s table) would from the same base.

Two measures, each exact about what it says:

- a **point** is within reach when its distance from the shoulder centre (the
  arm's base frame, (0, 0, d1)) is at most the TCP reach (``ArmModel.reach_m``
  with the tool's length): necessary, not sufficient;
- a **pose** is reached when the closed-form inverse kinematics has a solution
  within the joint limits: the arm can put its TCP exactly there.

``face_poses`` gives the poses a suction cup holds a part by: the TCP at the centre
of one of its flat faces, its z axis into the face. The spin about that axis does
not change whether a UR reaches the pose (it turns the last joint only, free over
+-360 degrees), so one pose per face stands for all.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.poses import z_frame
from furniplan.robot.arm import ARM_NAMES, ArmModel, arm_model
from furniplan.robot.kinematics import ArmKinematics

if TYPE_CHECKING:
    from furniplan.geometry.part import Part

FACES_TRIED = 6
"""How many of a part's flat faces (the largest) ``face_poses`` gives poses on."""

_DOWN_FACING_Z = -0.5  # a face whose outward normal points lower than this is under it


def face_poses(part: Part, T_world_part: NDArray[np.float64]) -> NDArray[np.float64]:
    """(k, 4, 4) TCP poses, world frame, at the centres of ``part``'s largest flat faces
    (up to ``FACES_TRIED``) at ``T_world_part``, the TCP's z axis into the face; faces
    turned to the floor (outward normal more than 30 degrees below horizontal) are left
    out. Empty (0, 4, 4) when the part has no such face."""
    out = []
    for face in part.planar_faces[:FACES_TRIED]:
        normal = T_world_part[:3, :3] @ face.normal
        if normal[2] < _DOWN_FACING_Z:
            continue
        T = np.eye(4)
        T[:3, :3] = z_frame(-normal)
        T[:3, 3] = T_world_part[:3, :3] @ face.centroid + T_world_part[:3, 3]
        out.append(T)
    return np.array(out).reshape(-1, 4, 4)


def reached(kin: ArmKinematics, poses: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(n,) whether ``kin``'s arm has an inverse-kinematics solution within its joint
    limits for each TCP pose of ``poses`` (n, 4, 4), world frame."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
    return np.array([bool(kin.ik(T)) for T in poses], dtype=bool)


def point_distances(
    shoulder: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n,) distances of ``points`` (n, 3) from ``shoulder`` (3,), metres."""
    return np.asarray(np.linalg.norm(np.asarray(points) - shoulder, axis=-1), dtype=float)


def shoulder_of(model: ArmModel, T_world_base: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) the world position of ``model``'s shoulder centre on a base at ``T_world_base``."""
    return np.asarray((T_world_base @ np.array([0.0, 0.0, model.d1, 1.0]))[:3], dtype=float)


def models_reaching_points(
    mounts: Mapping[str, tuple[NDArray[np.float64], float]],
    point_sets: Sequence[NDArray[np.float64]],
    skip: Sequence[str] = (),
) -> tuple[str, ...]:
    """The UR models (``ARM_NAMES`` order, but ``skip``) that, on every base of
    ``mounts`` (arm → (T_world_base (4, 4), its tool's length, metres)), have for each
    set of ``point_sets`` ((m, 3) each) some point within some arm's TCP reach."""
    found = []
    for name in ARM_NAMES:
        if name in skip:
            continue
        model = arm_model(name)
        shoulders = [(shoulder_of(model, T), model.reach_m(tool)) for T, tool in mounts.values()]
        if all(
            any(point_distances(s, pts).min() <= reach for s, reach in shoulders)
            for pts in point_sets
        ):
            found.append(name)
    return tuple(found)


def models_reaching_poses(
    mounts: Mapping[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
    pose_sets: Mapping[str, Sequence[NDArray[np.float64]]],
    skip: Sequence[str] = (),
) -> tuple[str, ...]:
    """The UR models (``ARM_NAMES`` order, but ``skip``), at the maker's joint limits,
    that on some base of ``mounts`` (arm → (T_world_base, T_flange_tcp), (4, 4) each)
    reach every pose of one of that arm's ``pose_sets`` ((k, 4, 4) each: one grasp at
    each pose the part must be held at)."""
    found = []
    for name in ARM_NAMES:
        if name in skip:
            continue
        model = arm_model(name)
        for arm, (T_base, T_tcp) in mounts.items():
            kin = ArmKinematics(model, T_base, T_tcp)
            if any(bool(np.all(reached(kin, poses))) for poses in pose_sets.get(arm, ())):
                found.append(name)
                break
    return tuple(found)


def models_text(models: Sequence[str]) -> str:
    """What to say of ``models`` (those that would reach a target from the same bases)."""
    if not models:
        return (
            "no UR model reaches it from these bases: move the bases nearer (a cell "
            "file, --cell; `furniplan cell suggest`) or check the units (--units)"
        )
    names = [model_label(m) for m in models]
    listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
    return f"from the same bases a {listed} would reach it (--cell: arms.<arm>.model)"


def model_label(name: str) -> str:
    """The maker's spelling of arm model ``name``: "ur10e" → "UR10e"."""
    return "UR" + name[2:]
