"""The independent plan check behind ``furniplan check plan.json``.

It proves a written plan on its own code path: the assembly sequence (each
removal path replayed against the parts still present, the contact rule at
every stage, an exact mesh boolean behind every hit), both arms' joint limits,
speeds and collisions (its own UR5 model, replayed at fine resolution), each
part carried rigidly and released at its final pose, and the holds. It reads
the plan and the assembly through the plan reader and the data types, and
imports none of furniplan's planners (``sequence/``, ``two_arm/``,
``motion/``, the grasp search, staging); ``tests/check/test_check.py``
says so.

    from furniplan.check import check_plan_file
    result = check_plan_file("out/table/plan.json")
    result.ok, result.problems
"""

from __future__ import annotations

from furniplan.check.plan_file import check_plan_file
from furniplan.check.sequence import check_disassembly
from furniplan.check.two_arm import CheckResult, CheckTolerances, check_two_arm_plan

__all__ = [
    "CheckResult",
    "CheckTolerances",
    "check_disassembly",
    "check_plan_file",
    "check_two_arm_plan",
]


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "Arm": "furniplan.check.arm_model",
    "cell_speeds": "furniplan.check.joints",
    "cell_obstacles": "furniplan.check.racks",
    "joint_problems": "furniplan.check.joints",
    "arms_of": "furniplan.check.two_arm",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
