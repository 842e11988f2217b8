"""The whole pipeline for one assembly: load → contacts → sequence → arms.

Used by the CLI and by batch runs; each stage is a plain function of the
previous stage's frozen values (DESIGN.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from furniplan.config import PlanConfig
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.plan import Plan
from furniplan.sequence.plan import DisassemblyPlan

_DEFAULT_CONFIG = PlanConfig()


@dataclass(frozen=True, eq=False)
class Outcome:
    """What planning one assembly produced: its inputs as loaded and the plan."""

    assembly: Assembly
    contacts: ContactGraph
    plan: Plan


def sequence_only_plan(assembly: Assembly, sequence: DisassemblyPlan) -> Plan:
    """The plan of ``--no-arms``: the assembly order and finishing paths, no arm motions."""
    return Plan(
        status="planned",
        assembly=assembly.name,
        source=assembly.source,
        arm_model="",
        T_world_base={},
        disassembly=sequence,
    )


def plan_arms(
    assembly: Assembly,
    sequence: DisassemblyPlan,
    config: PlanConfig,
    contacts: ContactGraph,
    staging: Path | None = None,
) -> Plan:
    """Both arms' motions for ``sequence`` (the assembly as loaded, not yet rotated)."""
    from furniplan.assembly.planner import plan_two_arm_assembly
    from furniplan.assembly.staging import load_staging

    staged = None if staging is None else load_staging(staging, assembly)
    as_loaded = np.allclose(sequence.T_world_assembly, np.eye(4), atol=1e-9)
    return plan_two_arm_assembly(
        assembly,
        sequence,
        None,
        config,
        contacts=contacts if as_loaded else None,
        staging=staged,
    )


def plan_path(
    path: Path,
    *,
    units: str = "auto",
    up: str = "z",
    config: PlanConfig = _DEFAULT_CONFIG,
    arms: bool = True,
    staging: Path | None = None,
) -> Outcome:
    """Plan the assembly in ``path``; ``arms=False`` stops after the sequence.

    Raises BlueprintError for bad input, NoPlanPossible when no plan exists and
    PlanningTimeout when none was found in ``config.timeout_s``.
    """
    from furniplan.blueprint import load_assembly
    from furniplan.geometry.contacts import analyse_contacts
    from furniplan.sequence.planner import plan_disassembly

    assembly = load_assembly(path, units=units, up=up, tolerances=config.tolerances)
    contacts = analyse_contacts(assembly, config.tolerances)
    sequence = plan_disassembly(assembly, config, contacts=contacts)
    if arms:
        plan = plan_arms(assembly, sequence, config, contacts, staging)
    else:
        plan = sequence_only_plan(assembly, sequence)
    return Outcome(assembly, contacts, plan)
