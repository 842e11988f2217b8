"""Disassembly sequence planning: which part leaves next, and how (paper, Alg. 1-2).

``planner.plan_disassembly`` plans; ``plan`` holds its values (``DisassemblyPlan``),
``explain`` its texts, ``orientation`` the resting poses, ``memo`` what its calls
for one plan request share (``SequenceMemo``). Each of its names
loads its module on first use, so reading a plan back does not load OMPL.
"""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "MoveLibrary": "furniplan.sequence.blocking",
    "pareto_slides": "furniplan.sequence.blocking",
    "Catch": "furniplan.sequence.caught",
    "candidate_directions": "furniplan.sequence.directions",
    "in_plane": "furniplan.sequence.directions",
    "Enclosure": "furniplan.sequence.enclosure",
    "format_no_plan": "furniplan.sequence.explain",
    "assembly_goal": "furniplan.sequence.goals",
    "clearing_distance": "furniplan.sequence.goals",
    "goal_direction": "furniplan.sequence.goals",
    "paper_goal": "furniplan.sequence.goals",
    "SequenceMemo": "furniplan.sequence.memo",
    "Move": "furniplan.sequence.moves",
    "straight_poses": "furniplan.sequence.moves",
    "pose_name": "furniplan.sequence.orientation",
    "resting_poses": "furniplan.sequence.orientation",
    "resting_transform": "furniplan.sequence.orientation",
    "DisassemblyPlan": "furniplan.sequence.plan",
    "RemovalPath": "furniplan.sequence.plan",
    "SequenceStats": "furniplan.sequence.plan",
    "Exclusions": "furniplan.sequence.planner",
    "plan_disassembly": "furniplan.sequence.planner",
    "DefaultProblem": "furniplan.sequence.problems",
    "StaticMoves": "furniplan.sequence.problems",
    "RRTRemover": "furniplan.sequence.removal_rrt",
    "RrtMemo": "furniplan.sequence.removal_rrt",
    "part_radius_m": "furniplan.sequence.removal_rrt",
    "removal_validity": "furniplan.sequence.removal_rrt",
    "AdjacencyGraph": "furniplan.sequence.rules",
    "components": "furniplan.sequence.rules",
    "cut_parts": "furniplan.sequence.rules",
    "rule_violation": "furniplan.sequence.rules",
    "iddfs": "furniplan.sequence.search",
    "memo_search": "furniplan.sequence.search",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
