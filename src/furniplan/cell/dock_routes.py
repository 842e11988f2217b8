"""Whether each arm gets to its tool changer's dock, with every tool on its stand: a
collision-free joint path (the planner's own RRT-Connect and validity checks) from
the arm's resting pose to ``DOCK_RISE_M`` above the dock, then straight down the
flange's axis onto it, the other arm at rest; in the empty cell (the pedestals, the
surface and the obstacles, the stand's body among them when the cell gives it).
Each route is timed within the arm's limits. ``furniplan cell check`` prints them;
a dock no route reaches is refused, naming the field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.cell.file import CellFileError
from furniplan.config import Tolerances
from furniplan.motion.joint_path import JointSearch, plan_joint_path
from furniplan.motion.timing import time_path
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool_specs import make_tool
from furniplan.robot.workcell import HOME_Q, Workcell
from furniplan.two_arm.arm_motion import FLOOR_SLACK_M
from furniplan.two_arm.dock_line import DOCK_RISE_M, line_down
from furniplan.two_arm.scene import ArmScene, CheckSettings, Counters, Layout
from furniplan.two_arm.tool_moves import TOOL_SPEED_M_S

_RRT_S = 2.0  # the joint search's budget, as the planner's transits get
_SEED = 1


@dataclass(frozen=True, eq=False)
class DockRoute:
    """One arm's way to its dock with one tool.

    arm, tool: the arm and the tool (spec) it carries there.
    q: (k, 6) float, radians: the joint path from rest to the dock (its last
        ``line`` rows the straight stretch down).
    duration_s: the route timed one way, rest to rest, within the arm's limits.
    """

    arm: str
    tool: str
    q: NDArray[np.float64]
    line: int
    duration_s: float


def dock_routes(cell: Workcell, source: str = "cell") -> list[DockRoute]:
    """Every arm's route to its dock with each tool on its stand. Raises
    ``CellFileError`` (``source`` starts it) naming the changer's ``stand_m`` when one
    has none."""
    routes = []
    for arm in cell.arm_names:
        changer = cell.changer_of(arm)
        if changer is None:
            continue
        for k, spec in enumerate(changer.tools):
            found = _route(cell, arm, spec)
            if isinstance(found, str):
                raise CellFileError(
                    f"{source}: arms.{arm}.tool_changer.stand_m: the arm finds no "
                    f"collision-free way to its dock with tools[{k}] ({spec}): {found}"
                )
            routes.append(found)
    return routes


def _route(cell: Workcell, arm: str, spec: str) -> DockRoute | str:
    """The route of ``arm`` carrying ``spec`` to its dock, or why there is none."""
    changer = cell.changer_of(arm)
    assert changer is not None
    other = next(a for a in cell.arm_names if a != arm)
    carrying = cell.with_tools({arm: make_tool(spec)})
    scene = ArmScene(
        carrying.collision_model(arm),
        carrying.collision_model(other),
        {},
        Layout(HOME_Q, {}),
        CheckSettings(Counters(), "dock", floor_z=cell.floor_z - FLOOR_SLACK_M),
    )
    model = cell.model_of(arm)
    flange = ArmKinematics(model, cell.mount(arm).T_world_base, np.eye(4))
    resolution = _resolution(scene)
    last = "no inverse-kinematics solution above the dock is free"
    T_above = changer.T_world_dock.copy()
    T_above[2, 3] += DOCK_RISE_M
    for sol in flange.ik(T_above, q_ref=HOME_Q):
        line = line_down(flange, scene, sol.q, changer.T_world_dock, resolution)
        if line is None:
            last = "the straight stretch down onto the dock collides or leaves the IK branch"
            continue
        found = plan_joint_path(scene, HOME_Q, sol.q, (model.lower_rad, model.upper_rad),
                                JointSearch(resolution, _RRT_S, _SEED))  # fmt: skip
        if found.q is None:
            last = f"RRT-Connect found no path from rest to above the dock ({found.status})"
            continue
        return DockRoute(arm, spec, np.vstack([found.q, line[1:]]), len(line) - 1,
                         _duration(carrying, arm, found.q, line))  # fmt: skip
    return last


def _resolution(scene: ArmScene) -> float:
    """The joint step no arm point moves more than the planner's motion step over."""
    radii = [scene.arm.max_displacement(np.zeros(6), np.eye(6)[i], 0.0) for i in range(6)]
    return Tolerances().arm_motion_step_m / float(np.linalg.norm(radii))


def _duration(
    cell: Workcell, arm: str, path: NDArray[np.float64], line: NDArray[np.float64]
) -> float:
    """The route's time: the joint path stopping at its corners, then the line at the
    planner's slow tool speed (the tool meets the stand)."""
    model = cell.model_of(arm)
    v, a = model.max_speed_rad_s, model.max_accel_rad_s2
    tcp = cell.kinematics(arm).tcp(line)[:, :3, 3]
    cap = model.max_tool_speed_m_s
    slow = TOOL_SPEED_M_S if cap is None else min(TOOL_SPEED_M_S, cap)
    there = time_path(path, v, a, stop_at_corners=True)
    down = time_path(line, v, a, stop_at_corners=False, tcp=tcp, tcp_speed_m_s=slow)
    return there.duration_s + down.duration_s
