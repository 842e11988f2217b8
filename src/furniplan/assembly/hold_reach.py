"""Which arm, with which tool, can hold each part home in the finished assembly: a
grasp on the part where every other part is placed, that the arm reaches at the
part's final pose free of the floor, itself and the parts. The last steps are where
a holder has least room, so ``--tool auto`` ranks pairs of tools by these holds,
after the parts either arm places (``tool_choice.py``). A ranking only: the planner
checks every hold it takes."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from furniplan.assembly.arm_motion import ArmMotion
from furniplan.assembly.graspable import workcell_for
from furniplan.assembly.problem import Problem
from furniplan.assembly.regrasp import spread_points
from furniplan.assembly.scene import Layout
from furniplan.config import PlanConfig
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.robot.grasp_options import GraspOptions
from furniplan.robot.tool import ParallelJawTool, Tool
from furniplan.robot.tool_grasps import friction_of, tool_grasps
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan

_POINTS_PER_FACE = 3
_GRASPS_TRIED = 30


def hold_reach(
    assembly: Assembly,
    contacts: ContactGraph,
    sequence: DisassemblyPlan,
    tools: Sequence[Tool],
    config: PlanConfig,
    workcell: Workcell | None = None,
) -> Mapping[tuple[str, str, str], bool]:
    """(tool spec, arm, part) → whether that arm, carrying that tool, can hold the part
    home with the rest of the assembly placed (``assembly`` and ``contacts`` in the
    frame of ``sequence``), in ``workcell`` (default: the paper's)."""
    out: dict[tuple[str, str, str], bool] = {}
    base = workcell_for(config) if workcell is None else workcell
    for tool in tools:
        cell = base.with_tools({a: tool for a in base.arm_names})
        motion = ArmMotion(Problem.build(assembly, contacts, sequence, cell, config))
        for part in assembly.names:
            for arm in cell.arm_names:
                out[(tool.spec, arm, part)] = _holds(motion, tool, arm, part)
    return out


def _holds(motion: ArmMotion, tool: Tool, arm: str, part: str) -> bool:
    """Whether ``arm`` reaches some grasp of ``part`` home, everything placed."""
    problem = motion.problem
    homes = {n: problem.final_pose(n) for n in problem.order}
    present = tuple(n for n in problem.order if n != part)
    options = GraspOptions(seed=problem.config.seed, friction=friction_of(problem.config))
    found = tool_grasps(tool, problem.assembly.part(part), problem.assembly, present, options)
    if isinstance(tool, ParallelJawTool):
        grasps = [c.grasp for c in found]
    else:  # a few cup points spread over each face, faces in turn
        faces = list(spread_points(found, _POINTS_PER_FACE).values())
        grasps = [c.grasp for k in range(_POINTS_PER_FACE) for pts in faces if k < len(pts)
                  for c in pts[k]]  # fmt: skip
    kin = problem.kin[arm]
    for g in grasps[:_GRASPS_TRIED]:
        motion.set_grip(arm, g.width_m)
        scene = motion.scene(arm, Layout(None, homes, touching=(part,)), "hold_reach")
        if any(scene(sol.q) for sol in kin.ik(homes[part] @ g.T_part_tcp)):
            return True
    return False
