"""furniplan.sim: an independent replay of plans in MuJoCo, with collision,
joint-limit, pose and gravity checks."""

from furniplan.sim.report import Collision, Drift, LimitViolation, PoseError, ValidationReport

__all__ = [
    "Collision",
    "Drift",
    "LimitViolation",
    "PoseError",
    "ValidationReport",
]


# The package's names, each imported from its module on first use (PEP 562): the
# planner's own simulations (``sim.steady``) load neither the replay nor MuJoCo.
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "fine_steps": "furniplan.sim.advance",
    "motion_reach_m": "furniplan.sim.advance",
    "UR_MODELS": "furniplan.sim.arms",
    "lifted_links": "furniplan.sim.axial",
    "plan_geometry": "furniplan.sim.arms",
    "ur_geometry": "furniplan.sim.arms",
    "MAX_PIECES": "furniplan.sim.convex",
    "approximate_pieces": "furniplan.sim.convex",
    "convex_pieces": "furniplan.sim.convex",
    "cup_on_surface": "furniplan.sim.grip_checks",
    "jaws_on_surface": "furniplan.sim.grip_checks",
    "pose_error": "furniplan.sim.grip_checks",
    "Frozen": "furniplan.sim.mjcf",
    "PartBody": "furniplan.sim.mjcf",
    "SceneOptions": "furniplan.sim.mjcf",
    "Weld": "furniplan.sim.mjcf",
    "build_scene": "furniplan.sim.mjcf",
    "all_on_tools": "furniplan.sim.physics",
    "TILT_DEG": "furniplan.sim.staged_check",
    "staged_falls": "furniplan.sim.staged_check",
    "tilted": "furniplan.sim.staged_check",
    "stage_simulation": "furniplan.sim.steady",
    "validate_plan": "furniplan.sim.validate",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
