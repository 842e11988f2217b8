"""The motion layer: conservative bounds of shapes, batched validity kernels,
the planner chains of an arm in joint space (``joint_path``) and of a part in
R3 or SE(3) (``part_path``), the one result both return (``MotionResult``), and
the time parameterisation of an arm's path by TOPP-RA (``timing``)."""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "ur_ik": "furniplan.motion.ik_kernels",
    "JointSearch": "furniplan.motion.joint_path",
    "path_states": "furniplan.motion.joint_path",
    "plan_joint_path": "furniplan.motion.joint_path",
    "segment_free": "furniplan.motion.joint_path",
    "seed_for": "furniplan.motion.ompl_query",
    "RrtQuery": "furniplan.motion.part_path",
    "RrtSettings": "furniplan.motion.part_path",
    "quaternion_matrix": "furniplan.motion.part_path",
    "quaternion_pose": "furniplan.motion.part_path",
    "rrt_connect": "furniplan.motion.part_path",
    "ToolSpeeds": "furniplan.motion.timing",
    "time_path": "furniplan.motion.timing",
    "time_tool_line": "furniplan.motion.timing",
    "time_waypoints": "furniplan.motion.timing",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
