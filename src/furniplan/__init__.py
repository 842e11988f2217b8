"""furniplan: plans the two-arm robotic assembly of polygonal furniture from its CAD model.

The public API is ``__all__``. Each name loads its module on first use, so
``import furniplan`` (and the ``furniplan`` command, whose deadline counts its
imports) stays quick.

Plan, write, read back and check a plan::

    import furniplan

    outcome = furniplan.plan_path("examples/box", units="mm")  # load, sequence, both arms
    furniplan.write_plan(outcome.plan, "out/plan.json", outcome.assembly)
    plan, assembly = furniplan.load_plan_and_assembly("out/plan.json")
    report = furniplan.validate_plan(plan, assembly)  # replayed in MuJoCo
    result = furniplan.check_plan_file("out/plan.json")  # the independent check

Stage by stage (each a plain function of the previous stage's values):
``load_assembly`` → ``analyse_contacts`` → ``plan_disassembly`` →
``plan_two_arm_assembly``. ``examples/`` holds runnable scripts.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from furniplan.lazy_names import lazy_names

__version__ = "0.1.0"

_API = {
    # inputs and settings
    "load_assembly": "furniplan.blueprint",
    "Assembly": "furniplan.geometry.assembly",
    "analyse_contacts": "furniplan.geometry.contacts",
    "ContactGraph": "furniplan.geometry.contacts",
    "PlanConfig": "furniplan.config",
    "Tolerances": "furniplan.config",
    # planning
    "plan_path": "furniplan.pipeline",
    "sequence_path": "furniplan.pipeline",
    "Site": "furniplan.pipeline",
    "Outcome": "furniplan.pipeline",
    "plan_disassembly": "furniplan.sequence.planner",
    "DisassemblyPlan": "furniplan.sequence.plan",
    "plan_two_arm_assembly": "furniplan.two_arm.planner",
    # the plan
    "Plan": "furniplan.plan",
    "Step": "furniplan.plan",
    "Segment": "furniplan.plan",
    "Event": "furniplan.plan",
    "Grasp": "furniplan.grasps.grasp",
    # reading, writing, checking
    "read_plan": "furniplan.io.plan_json",
    "write_plan": "furniplan.io.plan_json",
    "plan_to_dict": "furniplan.io.plan_json",
    "plan_from_dict": "furniplan.io.plan_json",
    "plan_id": "furniplan.io.plan_json",
    "load_plan_and_assembly": "furniplan.io.plan_files",
    "write_outputs": "furniplan.io.plan_outputs",
    "export_plan": "furniplan.io.export",
    "validate_plan": "furniplan.sim",
    "ValidationReport": "furniplan.sim",
    "check_plan_file": "furniplan.check",
    "CheckResult": "furniplan.check",
    # errors
    "FurniplanError": "furniplan.errors",
    "BlueprintError": "furniplan.errors",
    "ConfigError": "furniplan.errors",
    "NoPlanPossible": "furniplan.errors",
    "OutputError": "furniplan.errors",
    "PlanningTimeout": "furniplan.errors",
    "BudgetExhausted": "furniplan.errors",
}

__all__ = [
    "Assembly",
    "BlueprintError",
    "BudgetExhausted",
    "CheckResult",
    "ConfigError",
    "ContactGraph",
    "DisassemblyPlan",
    "Event",
    "FurniplanError",
    "Grasp",
    "NoPlanPossible",
    "Outcome",
    "OutputError",
    "Plan",
    "PlanConfig",
    "PlanningTimeout",
    "Segment",
    "Site",
    "Step",
    "Tolerances",
    "ValidationReport",
    "__version__",
    "analyse_contacts",
    "check_plan_file",
    "export_plan",
    "load_assembly",
    "load_plan_and_assembly",
    "plan_disassembly",
    "plan_from_dict",
    "plan_id",
    "plan_path",
    "plan_to_dict",
    "plan_two_arm_assembly",
    "read_plan",
    "sequence_path",
    "validate_plan",
    "write_outputs",
    "write_plan",
]

if TYPE_CHECKING:
    from furniplan.blueprint import load_assembly
    from furniplan.check import CheckResult, check_plan_file
    from furniplan.config import PlanConfig, Tolerances
    from furniplan.errors import (
        BlueprintError,
        BudgetExhausted,
        ConfigError,
        FurniplanError,
        NoPlanPossible,
        OutputError,
        PlanningTimeout,
    )
    from furniplan.geometry.assembly import Assembly
    from furniplan.geometry.contacts import ContactGraph, analyse_contacts
    from furniplan.grasps.grasp import Grasp
    from furniplan.io.export import export_plan
    from furniplan.io.plan_files import load_plan_and_assembly
    from furniplan.io.plan_json import plan_from_dict, plan_id, plan_to_dict, read_plan, write_plan
    from furniplan.io.plan_outputs import write_outputs
    from furniplan.pipeline import Outcome, Site, plan_path, sequence_path
    from furniplan.plan import Event, Plan, Segment, Step
    from furniplan.sequence.plan import DisassemblyPlan
    from furniplan.sequence.planner import plan_disassembly
    from furniplan.sim import ValidationReport, validate_plan
    from furniplan.two_arm.planner import plan_two_arm_assembly

__getattr__, __dir__ = lazy_names(__name__, _API)
