"""Grasps for whichever tool an arm carries: suction grasps for the cup,
antipodal grasps for parallel jaws; and why a tool has none."""

from __future__ import annotations

from furniplan import phase_clock
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.geometry.touching import Touching
from furniplan.grasps.antipodal import (
    Friction,
    antipodal_candidates,
    explain_no_antipodal_proof,
)
from furniplan.grasps.grasp_options import GraspOptions
from furniplan.grasps.grasps import (
    GraspCandidate,
    explain_no_grasp_proof,
    grasp_candidates,
)
from furniplan.grasps.suction_tool_fit import ToolCheck
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool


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
    if isinstance(tool, ParallelJawTool):
        return antipodal_candidates(part, assembly, tool, present=present, options=options)
    assert isinstance(tool, VacuumTool)
    return grasp_candidates(part, assembly, ToolCheck.of(tool), present=present,
                            seed=options.seed, spots=options.spots)  # fmt: skip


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
    if isinstance(tool, ParallelJawTool):
        return explain_no_antipodal_proof(
            part, assembly, tool, present=present, options=GraspOptions(friction=friction)
        )
    assert isinstance(tool, VacuumTool)
    return explain_no_grasp_proof(
        part, assembly, ToolCheck.of(tool), contacts=contacts, present=present
    )


def friction_of(config: object) -> Friction:
    """The holding model of a ``PlanConfig``."""
    return Friction(
        mu=float(getattr(config, "friction", 0.5)),
        density_kg_m3=float(getattr(config, "density_kg_m3", 700.0)),
        push_n=float(getattr(config, "insert_push_n", 20.0)),
    )
