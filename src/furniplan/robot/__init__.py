"""The robots: UR arm models (``arm``), kinematics (``kinematics``), the collision
model (``arm_collision``), tools (``tool``, by name ``tool_specs``), reach without
planning (``reach_models``) and the workcell (``workcell``). Grasp search is
``furniplan.grasps``'s.

Each of its names loads its module on first use, so a module that needs only a
tool does not load the numba kernels behind the collision model.
"""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "ARM_NAMES": "furniplan.robot.arm",
    "arm_model": "furniplan.robot.arm",
    "ArmCollisionModel": "furniplan.robot.arm_collision",
    "cell_to_dict": "furniplan.robot.cell_record",
    "ArmKinematics": "furniplan.robot.kinematics",
    "branch_of": "furniplan.robot.kinematics",
    "branch_signs": "furniplan.robot.kinematics",
    "dh_frames": "furniplan.robot.kinematics",
    "dh_link_constants": "furniplan.robot.kinematics",
    "wrap_to_limits": "furniplan.robot.kinematics",
    "LinkShape": "furniplan.robot.link_shapes",
    "PEDESTAL": "furniplan.robot.link_shapes",
    "face_poses": "furniplan.robot.reach_models",
    "model_label": "furniplan.robot.reach_models",
    "models_reaching_points": "furniplan.robot.reach_models",
    "models_reaching_poses": "furniplan.robot.reach_models",
    "models_text": "furniplan.robot.reach_models",
    "reached": "furniplan.robot.reach_models",
    "ParallelJawTool": "furniplan.robot.tool",
    "ROBOTIQ_2F140": "furniplan.robot.tool",
    "ROBOTIQ_2F85": "furniplan.robot.tool",
    "VacuumTool": "furniplan.robot.tool",
    "make_tool": "furniplan.robot.tool_specs",
    "parse_tools": "furniplan.robot.tool_specs",
    "tool_from_dict": "furniplan.robot.tool_specs",
    "HOME_Q": "furniplan.robot.workcell",
    "default_workcell": "furniplan.robot.workcell",
    "reach_check": "furniplan.robot.workcell",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
