"""The robots: UR arm models, kinematics, collision model, vacuum tool and workcell."""

from furniplan.robot.arm import ARM_NAMES, ArmModel, LinkSizes, arm_model
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.kinematics import (
    ArmKinematics,
    Branch,
    IkSolution,
    branch_of,
    branch_signs,
    dh_frames,
    wrap_to_limits,
)
from furniplan.robot.link_shapes import LinkShape
from furniplan.robot.mesh_poses import MeshPose
from furniplan.robot.tool import VacuumTool
from furniplan.robot.workcell import (
    DEFAULT_BASES,
    HOME_Q,
    ArmMount,
    Workcell,
    base_facing,
    default_workcell,
    reach_check,
)

__all__ = [
    "ARM_NAMES",
    "DEFAULT_BASES",
    "HOME_Q",
    "ArmCollisionModel",
    "ArmKinematics",
    "ArmModel",
    "ArmMount",
    "Branch",
    "IkSolution",
    "LinkShape",
    "LinkSizes",
    "MeshPose",
    "VacuumTool",
    "Workcell",
    "arm_model",
    "base_facing",
    "branch_of",
    "branch_signs",
    "default_workcell",
    "dh_frames",
    "reach_check",
    "wrap_to_limits",
]
