"""The whole pipeline for one assembly: load → contacts → sequence → arms.

Used by the CLI and by batch runs; each stage is a plain function of the
previous stage's frozen values (docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from furniplan import deadline
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.plan import Plan
from furniplan.sequence.plan import DisassemblyPlan

if TYPE_CHECKING:
    from furniplan.robot.workcell import Workcell
    from furniplan.two_arm.graspable import Coverage

_DEFAULT_CONFIG = PlanConfig()


@dataclass(frozen=True, eq=False)
class Outcome:
    """What planning one assembly produced: its inputs as loaded and the plan."""

    assembly: Assembly
    contacts: ContactGraph
    plan: Plan


def sequence_only_plan(
    assembly: Assembly, sequence: DisassemblyPlan, config: PlanConfig = _DEFAULT_CONFIG
) -> Plan:
    """The plan of ``--no-arms``: the assembly order and finishing paths, no arm motions."""
    return Plan(
        status="planned",
        assembly=assembly.name,
        source=assembly.source,
        arm_model="",
        T_world_base={},
        disassembly=sequence,
        blueprint_units=assembly.units,
        blueprint_scale=assembly.scale,
        density_kg_m3=config.density_kg_m3,
    )


def plan_arms(
    assembly: Assembly,
    sequence: DisassemblyPlan,
    config: PlanConfig,
    contacts: ContactGraph,
    staging: Path | None = None,
    cover: Coverage | None = None,
    cell: Workcell | None = None,
) -> Plan:
    """Both arms' motions for ``sequence`` (the assembly as loaded, not yet rotated),
    in ``cell`` (a cell file's; default the paper's), with the tools ``config`` fixes
    or, with ``--tool auto``, a pair of the offer (``cover``: what ``check_graspable``
    returned; checked here when omitted). A part no arm can carry is refused first.

    With ``orientation="auto"`` and no staging file, when the arms find no plan
    in the sequence's resting pose, the next resting pose with a disassembly is
    tried, within ``config.timeout_s`` in all (``orchestrator.plan_poses``). The steps
    a plan leaves to statics are confirmed in MuJoCo (``sim.steady``).
    """
    from furniplan.sim.steady import stage_simulation
    from furniplan.staging.staging_file import load_staging
    from furniplan.two_arm.graspable import arm_offer, check_graspable, workcell_for
    from furniplan.two_arm.orchestrator import ArmRequest, plan_poses
    from furniplan.two_arm.outcome import error_of
    from furniplan.two_arm.payload import check_payload
    from furniplan.two_arm.tool_choice import plan_with_tools

    staged = None if staging is None else load_staging(staging, assembly)
    termination = Termination.within(config.timeout_s)
    workcell = workcell_for(config, cell=cell)
    offers = {
        a: (workcell.tool_of(a),) if config.tools is not None else arm_offer(config, cell, a)
        for a in workcell.arm_names
    }
    check_payload(assembly, workcell, offers, config)
    if cover is None:
        cover = check_graspable(assembly, config, cell=cell)
    simulate = stage_simulation(config)
    request = ArmRequest(assembly, contacts, config, workcell, staged, simulate)
    out = plan_with_tools(request, sequence, termination, cover, plan_poses)
    if isinstance(out, Plan):
        return out
    raise error_of(out)


def plan_path(
    path: Path,
    *,
    units: str = "auto",
    up: str = "z",
    config: PlanConfig = _DEFAULT_CONFIG,
    arms: bool = True,
    staging: Path | None = None,
    cell: Workcell | None = None,
    scale: float = 1.0,
) -> Outcome:
    """Plan the assembly in ``path`` in ``cell`` (default: the paper's), enlarged
    ``scale`` times; ``arms=False`` stops after the sequence.

    Raises BlueprintError for bad input, NoPlanPossible when no plan exists and
    PlanningTimeout when none was found in ``config.timeout_s``.
    """
    from furniplan.blueprint import load_assembly
    from furniplan.geometry.contacts import analyse_contacts
    from furniplan.sequence.planner import plan_disassembly

    with deadline.phase("loading meshes"):
        assembly = load_assembly(
            path, units=units, up=up, tolerances=config.tolerances, scale=scale
        )
    with deadline.phase("analysing contacts"):
        contacts = analyse_contacts(assembly, config.tolerances)
    if arms:
        from furniplan.two_arm.graspable import check_graspable

        cover = check_graspable(assembly, config, cell=cell)  # no order gives a grasp
    with deadline.phase("planning the sequence"):
        sequence = plan_disassembly(assembly, config, contacts=contacts)
    if arms:
        with deadline.phase("planning both arms"):
            plan = plan_arms(assembly, sequence, config, contacts, staging, cover, cell)
    else:
        plan = sequence_only_plan(assembly, sequence, config)
    return Outcome(assembly, contacts, plan)
