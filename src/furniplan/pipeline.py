"""The whole pipeline for one assembly: load → contacts → sequence → arms.

Used by the CLI and by batch runs; each stage is a plain function of the
previous stage's frozen values (DESIGN.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.config import PlanConfig
from furniplan.deadline import deadline_for, timeout_error
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.plan import Plan
from furniplan.sequence.orientation import pose_name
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
    """Both arms' motions for ``sequence`` (the assembly as loaded, not yet rotated).
    Call ``check_graspable`` first: it is not repeated here.

    With ``orientation="auto"`` and no staging file, when the arms find no plan
    in the sequence's resting pose, the next resting pose with a disassembly is
    tried, within ``config.timeout_s`` in all: a table laid on its side may be
    beyond the arms where, upside down, it is not.
    """
    from furniplan.assembly.planner import plan_two_arm_assembly
    from furniplan.assembly.staging_file import load_staging
    from furniplan.sequence.planner import plan_disassembly

    staged = None if staging is None else load_staging(staging, assembly)
    deadline = deadline_for(config.timeout_s)
    failed: list[tuple[NDArray[np.float64], str]] = []
    budget = False  # some pose failed only for a sampling budget: not a proof
    while True:
        left = replace(config, timeout_s=deadline - time.monotonic())
        try:
            return plan_two_arm_assembly(
                assembly, sequence, None, left, contacts=contacts, staging=staged,
                check_tools=False,
            )  # fmt: skip
        except (NoPlanPossible, BudgetExhausted) as err:
            if config.orientation != "auto" or staged is not None:
                raise
            budget |= isinstance(err, BudgetExhausted)
            reason = err.tried if isinstance(err, BudgetExhausted) else err.reason
            failed.append((sequence.T_world_assembly, reason))
        except PlanningTimeout as err:
            if not failed:
                raise
            raise PlanningTimeout(f"{err}; before that, {_poses_text(failed)}", err.phase) from None
        # Poses left untried when time runs out: not proven, exit 3.
        if time.monotonic() > deadline:
            raise timeout_error(config.timeout_s, _poses_text(failed))
        try:
            sequence = plan_disassembly(
                assembly,
                replace(config, timeout_s=deadline - time.monotonic()),
                contacts=contacts,
                skip_poses=[T for T, _ in failed],
            )
        except BudgetExhausted as err:
            # The other poses' removals were cut by a sampling budget: not proven either.
            text = f"{_poses_text(failed)}; {err}"
            raise BudgetExhausted(text, err.phase, text) from None
        except PlanningTimeout:
            raise timeout_error(config.timeout_s, _poses_text(failed)) from None
        except NoPlanPossible as err:
            text = _poses_text(failed) + f"; {err}"
            if budget:
                raise BudgetExhausted(
                    f"{text}; not proven impossible: a sampling budget ended a search (a "
                    "joint-space or removal search, or the parallel-jaw grasps tried)",
                    "planning both arms", text,
                ) from None  # fmt: skip
            raise NoPlanPossible(text) from None


def _poses_text(failed: list[tuple[NDArray[np.float64], str]]) -> str:
    return "; ".join(f"{pose_name(T)}: {reason}" for T, reason in failed)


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

    with deadline.phase("loading meshes"):
        assembly = load_assembly(path, units=units, up=up, tolerances=config.tolerances)
    with deadline.phase("analysing contacts"):
        contacts = analyse_contacts(assembly, config.tolerances)
    if arms:
        from furniplan.assembly.graspable import check_graspable

        check_graspable(assembly, config)  # before any search: no order gives a grasp
    with deadline.phase("planning the sequence"):
        sequence = plan_disassembly(assembly, config, contacts=contacts)
    if arms:
        with deadline.phase("planning both arms"):
            plan = plan_arms(assembly, sequence, config, contacts, staging)
    else:
        plan = sequence_only_plan(assembly, sequence)
    return Outcome(assembly, contacts, plan)
