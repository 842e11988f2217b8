"""Disassembly sequence planning: which part leaves next, and how (paper, Alg. 1-2)."""

from furniplan.sequence.explain import format_no_plan, format_plan
from furniplan.sequence.orientation import resting_poses
from furniplan.sequence.plan import DisassemblyPlan, RemovalPath, SequenceStats
from furniplan.sequence.planner import Exclusions, plan_disassembly

__all__ = [
    "DisassemblyPlan",
    "Exclusions",
    "RemovalPath",
    "SequenceStats",
    "format_no_plan",
    "format_plan",
    "plan_disassembly",
    "resting_poses",
]
