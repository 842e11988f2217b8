"""The straight stretch onto a tool changer's dock: the flange ``DOCK_RISE_M`` above
the dock comes straight down the flange's axis onto it, on one inverse-kinematics
branch (and leaves it up the same way). ``cell check`` (``cell/dock_routes.py``) and
the planner's tool changes inside a plan (``tool_changes.py``) take the same stretch."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.motion.joint_path import path_states
from furniplan.robot.kinematics import ArmKinematics
from furniplan.two_arm.cartesian import follow, line_poses
from furniplan.two_arm.scene import ArmScene

DOCK_RISE_M = 0.1
"""How far above the dock the arm comes down straight along the flange's axis (and
leaves it up again): a tool slides onto and off its stand's fork along it."""

_LINE_STEP_M = 0.005  # no arm point moves more between two samples, as the planner's tool lines


def line_down(
    flange: ArmKinematics,
    scene: ArmScene,
    q_above: NDArray[np.float64],
    T_dock: NDArray[np.float64],
    resolution: float,
) -> NDArray[np.float64] | None:
    """(k, 6) the straight stretch from ``q_above`` (the flange ``DOCK_RISE_M`` above the
    dock) down onto the dock on its IK branch (``cartesian.follow``, as every tool line
    of the planner), free in ``scene`` at joint step ``resolution``; None when it is
    not. The planner's moves to and from the stand inside a plan take the same stretch."""
    down = line_poses(flange.flange(q_above), np.array([0.0, 0.0, -DOCK_RISE_M]))
    down[1] = T_dock
    line = follow(flange, scene.arm, down, q_above, step_m=_LINE_STEP_M).q
    if line is None:
        return None
    return line if scene.first_invalid(path_states(line, resolution)) < 0 else None
