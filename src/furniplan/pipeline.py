"""The whole pipeline for one assembly: load → contacts → sequence → arms.

Used by the CLI and by batch runs; each stage is a plain function of the
previous stage's frozen values (docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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
    from furniplan.sequence.memo import SequenceMemo
    from furniplan.two_arm.graspable import Coverage

_DEFAULT_CONFIG = PlanConfig()


@dataclass(frozen=True, eq=False)
class Site:
    """Where the arms work: the cell (None: the paper's) and, from a ``--staging``
    file, where each part waits (None: the planner stages every part)."""

    cell: Workcell | None = None
    staging: Path | None = None


_PAPER_SITE = Site()


@dataclass(frozen=True, eq=False)
class Found:
    """What the stages before the arms found, for the arms to reuse: each tool's grasp
    coverage (``check_graspable``; None: checked when the arms are planned) and the
    memo the sequence was planned with (``sequence/memo.py``; None: a new one)."""

    cover: Coverage | None = None
    sequence_memo: SequenceMemo | None = None


_NOTHING_FOUND = Found()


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
    site: Site = _PAPER_SITE,
    found: Found = _NOTHING_FOUND,
) -> Plan:
    """Both arms' motions for ``sequence`` (the assembly as loaded, not yet rotated),
    at ``site`` (default: the paper's cell), with the tools ``config`` fixes
    or, with ``--tool auto``, a pair of the offer (``found.cover``: what
    ``check_graspable`` returned; checked here when omitted). A part no arm can carry
    is refused first. ``found.sequence_memo``: the memo ``sequence`` was planned with,
    for the orders and poses planned after it.

    With ``orientation="auto"`` and no staging file, when the arms find no plan
    in the sequence's resting pose, the next resting pose with a disassembly is
    tried, within ``config.timeout_s`` in all (``orchestrator.plan_poses``). The steps
    a plan leaves to statics are confirmed in MuJoCo (``sim.steady``).
    """
    from furniplan.sim.steady import stage_simulation
    from furniplan.staging.staging_file import load_staging
    from furniplan.two_arm.change_choice import plan_with_tools
    from furniplan.two_arm.graspable import check_graspable
    from furniplan.two_arm.orchestrator import ArmRequest
    from furniplan.two_arm.outcome import error_of
    from furniplan.two_arm.pose_turns import plan_poses

    cell = site.cell
    staged = None if site.staging is None else load_staging(site.staging, assembly)
    termination = Termination.within(config.timeout_s)
    workcell = check_payload_at(assembly, config, site)
    cover = found.cover
    if cover is None:
        cover = check_graspable(assembly, config, cell=cell)
    simulate = stage_simulation(config)
    request = ArmRequest(assembly, contacts, config, workcell, staged, simulate)
    if found.sequence_memo is not None:
        request = replace(request, sequence_memo=found.sequence_memo)
    out = plan_with_tools(request, sequence, termination, cover, plan_poses)
    if isinstance(out, Plan):
        return out
    raise error_of(out)


def plan_path(
    path: Path,
    *,
    units: str = "auto",
    up: str = "z",
    scale: float = 1.0,
    config: PlanConfig = _DEFAULT_CONFIG,
    site: Site = _PAPER_SITE,
) -> Outcome:
    """Plan the assembly in ``path``, enlarged ``scale`` times, at ``site`` (default:
    the paper's cell): its sequence and both arms.

    Raises BlueprintError for bad input, NoPlanPossible when no plan exists and
    PlanningTimeout when none was found in ``config.timeout_s``.
    """
    from furniplan.sequence.memo import SequenceMemo
    from furniplan.two_arm.graspable import check_graspable

    assembly, contacts = _loaded(path, units, up, scale, config)
    check_payload_at(assembly, config, site)  # no order lightens a part
    cover = check_graspable(assembly, config, cell=site.cell)  # nor gives a grasp
    memo = SequenceMemo()  # the first sequence's work, for the orders planned after it
    sequence = _sequence(assembly, contacts, config, memo)
    with deadline.phase("planning both arms"):
        plan = plan_arms(assembly, sequence, config, contacts, site, Found(cover, memo))
    return Outcome(assembly, contacts, plan)


def check_payload_at(assembly: Assembly, config: PlanConfig, site: Site = _PAPER_SITE) -> Workcell:
    """The workcell ``config`` plans in at ``site``, once every part is shown to be
    within some arm's payload with some tool it may use; else ``NoPlanPossible``
    naming the part and the numbers (no order or motion changes a mass)."""
    from furniplan.two_arm.graspable import arm_offer, workcell_for
    from furniplan.two_arm.payload import check_payload

    workcell = workcell_for(config, cell=site.cell)
    offers = {
        a: (workcell.tool_of(a),) if config.tools is not None else arm_offer(config, site.cell, a)
        for a in workcell.arm_names
    }
    check_payload(assembly, workcell, offers, config)
    return workcell


def sequence_path(
    path: Path,
    *,
    units: str = "auto",
    up: str = "z",
    scale: float = 1.0,
    config: PlanConfig = _DEFAULT_CONFIG,
) -> Outcome:
    """The assembly in ``path`` planned as ``plan_path`` does, but the sequence only
    (``--no-arms``): its order and finishing paths, no arm motions."""
    assembly, contacts = _loaded(path, units, up, scale, config)
    plan = sequence_only_plan(assembly, _sequence(assembly, contacts, config), config)
    return Outcome(assembly, contacts, plan)


def _loaded(
    path: Path, units: str, up: str, scale: float, config: PlanConfig
) -> tuple[Assembly, ContactGraph]:
    from furniplan.blueprint import load_assembly
    from furniplan.geometry.contacts import analyse_contacts

    with deadline.phase("loading meshes"):
        assembly = load_assembly(
            path, units=units, up=up, tolerances=config.tolerances, scale=scale
        )
    with deadline.phase("analysing contacts"):
        return assembly, analyse_contacts(assembly, config.tolerances)


def _sequence(
    assembly: Assembly,
    contacts: ContactGraph,
    config: PlanConfig,
    memo: SequenceMemo | None = None,
) -> DisassemblyPlan:
    from furniplan.sequence.planner import plan_disassembly

    with deadline.phase("planning the sequence"):
        return plan_disassembly(assembly, config, contacts=contacts, memo=memo)
