"""Whether a step's partial assembly stays put: under gravity and the step's insertion
push, with the part a holding arm grips fixed (or none), at the plan's friction.

The quick quasi-static screen of ``furniplan.statics`` decides while planning; the
steps of the final plan that rely on it are confirmed once in a simulator
(``confirm_steady``, given ``sim.steady.stage_simulation``), and ``validate --physics``
asks it again.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.plan import Plan, Step
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.statics import Stage, StaticModel, Verdict, check_stage, insertion_push
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.outcome import Failure, Status
from furniplan.two_arm.problem import Problem

SimulateStage = Callable[[StaticModel, Stage], str]
"""A simulator's answer for a stage: "" when every part stays put, else which moved."""


def push_direction(sequence: DisassemblyPlan, part: str) -> NDArray[np.float64] | None:
    """(3,) unit vector: the last direction part ``part`` moves in along its finishing
    path, into the assembly; None when its path ends without moving."""
    path = sequence.finishing_path(part)
    for k in range(len(path) - 1, 0, -1):
        d = path[k][:3, 3] - path[k - 1][:3, 3]
        norm = float(np.linalg.norm(d))
        if norm > 1e-9:
            return d / norm
    return None


def steady(
    problem: Problem,
    caches: PlanCaches,
    placed: Iterable[str],
    held: str | None,
    inserted: str | None,
) -> Verdict:
    """Whether the parts ``placed`` stay put while ``inserted`` (None: nothing) comes
    home, with part ``held`` (None: no part) gripped by a holding arm."""
    present = frozenset(placed)
    fixed = frozenset() if held is None else frozenset({held})
    key = (present, fixed, inserted)
    known = caches.steady.get(key)
    if known is None:
        stage = step_stage(problem.statics, problem.sequence, present, held, inserted,
                           problem.config.insert_push_n)  # fmt: skip
        known = caches.steady[key] = check_stage(problem.statics, stage, problem.config.friction)
    return known


def step_stage(
    model: StaticModel,
    sequence: DisassemblyPlan,
    placed: Iterable[str],
    held: str | None,
    inserted: str | None,
    push_n: float,
) -> Stage:
    """The stage of a step: the parts ``placed``, part ``held`` fixed (None: none), and
    the push of ``push_n`` newtons of part ``inserted`` (None: none) along its finishing
    path on the parts it meets."""
    present = frozenset(placed)
    direction = None if inserted is None else push_direction(sequence, inserted)
    loads: tuple = ()
    if inserted is not None and direction is not None:
        loads = insertion_push(model, inserted, present, direction, push_n)
    fixed = frozenset() if held is None else frozenset({held}) & present
    return Stage(present, fixed, tuple(ld for ld in loads if ld.part in present))


def simulated_moves(
    model: StaticModel, plan: Plan, push_n: float, simulate: SimulateStage
) -> list[tuple[Step, str]]:
    """Each step whose plan says the parts placed stay put as they are (unheld after the
    first, or held with no note that they rely on fastening) and moves in ``simulate``
    (the insertion pushing with ``push_n`` newtons), with what moved."""
    if plan.disassembly is None:
        return []
    out = []
    for st in plan.steps[1:]:
        if st.hold_arm is not None and st.fasten:
            continue
        # The command's deadline holds here too: a plan confirmed late is a timeout.
        deadline.check(f"step {st.index + 1} of {len(plan.steps)} confirmed in the simulator")
        placed = [s.part for s in plan.steps[: st.index]]
        stage = step_stage(model, plan.disassembly, placed, st.held_part, st.part, push_n)
        moved = simulate(model, stage)
        if moved:
            out.append((st, moved))
    return out


def confirm_steady(problem: Problem, plan: Plan, simulate: SimulateStage) -> Plan | Failure:
    """``plan`` with each step that relies on the quasi-static screen confirmed by
    ``simulate``: a held step whose parts move there is noted as relying on fastening;
    an unheld one voids the plan (not a proof: the holds tried were a sample)."""
    steps = list(plan.steps)
    for st, moved in simulated_moves(problem.statics, plan, problem.config.insert_push_n,
                                     simulate):  # fmt: skip
        if st.hold_arm is None:
            text = (f"step {st.index + 1} ({st.part!r}) would go unheld, but in the "
                    f"simulator {moved}")  # fmt: skip
            return Failure(Status.BUDGET, text, text, part=st.part, step=st.index)
        steps[st.index] = replace(st, fasten=f"unfastened, in the simulator {moved}")
    return replace(plan, steps=tuple(steps))
