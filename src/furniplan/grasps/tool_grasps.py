"""Grasps for whichever tool an arm carries (the tool's ``GraspSearch``): suction
grasps for the cup, antipodal grasps for parallel jaws; and why a tool has none."""

from __future__ import annotations

from furniplan import phase_clock
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.geometry.touching import Touching
from furniplan.grasps.grasp import GraspCandidate
from furniplan.grasps.grasp_options import Friction, GraspOptions
from furniplan.grasps.jaws.antipodal import JawSearch
from furniplan.grasps.search import GraspSearch
from furniplan.grasps.suction.cup_grasps import CupSearch
from furniplan.grasps.suction.tool_fit import ToolCheck
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool


def search_for(tool: Tool) -> GraspSearch:
    """``tool``'s grasp search."""
    if isinstance(tool, ParallelJawTool):
        return JawSearch(tool)
    assert isinstance(tool, VacuumTool)
    return CupSearch(ToolCheck.of(tool))


@phase_clock.timed("grasps")
def tool_grasps(
    tool: Tool,
    part: Part,
    assembly: Assembly,
    present: tuple[str, ...] | None = None,
    options: GraspOptions = GraspOptions(),  # noqa: B008 - frozen, safe as a default
) -> tuple[GraspCandidate, ...]:
    """The grasps of ``part`` at its final pose that ``tool`` has, best first, with
    the parts ``present`` (default: all the others) as obstacles."""
    return search_for(tool).candidates(part, assembly, present, options)


@phase_clock.timed("grasps")
def no_tool_grasp_proof(
    tool: Tool,
    part: Part,
    assembly: Assembly,
    contacts: Touching | None = None,
    *,
    present: tuple[str, ...] | None = None,
    friction: Friction = Friction(),  # noqa: B008
) -> tuple[str, bool]:
    """Why ``tool_grasps`` (same options) finds nothing ("" when it finds a grasp), and
    whether that is proven (a fact of the part's shape, weight and the tool) or only
    the end of the finite sample of grasps tried."""
    return search_for(tool).why_none(part, assembly, present, contacts, friction)


def friction_of(config: object) -> Friction:
    """The holding model of a ``PlanConfig``."""
    return Friction(
        mu=float(getattr(config, "friction", 0.5)),
        density_kg_m3=float(getattr(config, "density_kg_m3", 700.0)),
        push_n=float(getattr(config, "insert_push_n", 20.0)),
    )
