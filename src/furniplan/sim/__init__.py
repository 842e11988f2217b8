"""furniplan.sim: an independent replay of plans in MuJoCo, with collision,
joint-limit, pose and gravity checks."""

from furniplan.sim.report import Collision, Drift, LimitViolation, PoseError, ValidationReport
from furniplan.sim.validate import validate_plan

__all__ = [
    "Collision",
    "Drift",
    "LimitViolation",
    "PoseError",
    "ValidationReport",
    "validate_plan",
]
