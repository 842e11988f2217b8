"""One arm's program as a sequence of operations on the sample grid.

A program streams its samples in runs (one run: consecutive samples of one
piece) and, between runs, does what happens at an instant: a tool change, a
hold or release of the assembly (recorded, nothing to drive), a hand-over
signal or wait. Parallel jaws open only as far as the planner checked them
(``PlanTimeline.jaw_width``): round the part they let go of, and round the next
part from the transit to it on ("open" instants, ``width_m`` apart). The
URScript writer renders it; the tests read it back.
"""

from __future__ import annotations

from dataclasses import dataclass

from furniplan.io.export.handover import (
    SAME_INSTANT_S,
    Handover,
    Key,
    check_rendezvous,
    handovers,
)
from furniplan.io.export.sampler import ArmSamples, first_sample_after, sample_arm
from furniplan.plan import Plan
from furniplan.plan_timeline import TOOL_ON, PlanTimeline


@dataclass(frozen=True)
class Run:
    """Stream samples ``n0`` to ``n1 - 1``, all from piece ``piece``."""

    piece: int
    n0: int
    n1: int


@dataclass(frozen=True)
class Instant:
    """What happens between two samples.

    what: "tool_on", "tool_off", "hold", "release" (plan events), "signal" or
    "wait" (hand-over ``handover``), "open" (parallel jaws opened to ``width_m``
    round ``part``, about to be picked), "tool_unlock" and "tool_lock" (a tool
    change, docked: the old tool ``from_tool`` released to the stand as the change
    starts, the new one ``tool`` locked on as it ends). time_s: when the plan has it.
    width_m: pads apart once a jaw tool lets go ("tool_off") or opens ("open").
    """

    what: str
    time_s: float
    part: str = ""
    handover: int = -1
    width_m: float = 0.0
    tool: str = ""
    from_tool: str = ""


Op = Run | Instant


@dataclass(frozen=True, eq=False)
class ArmProgram:
    arm: str
    samples: ArmSamples
    ops: tuple[Op, ...]


def _instants(plan: Plan, arm: str, found: tuple[Handover, ...]) -> list[tuple[Key, Instant]]:
    out: list[tuple[Key, Instant]] = []
    for h in found:
        if h.signaller == arm:
            out.append((h.signal_at, Instant("signal", h.time_s, handover=h.index)))
        if h.waiter == arm:
            out.append((h.wait_at, Instant("wait", h.wait_at.time_s, handover=h.index)))
    records = plan.tool_records(arm).values()
    jaws = any(r.get("kind") == "parallel" for r in records)
    timeline = PlanTimeline(plan) if jaws else None
    for i, e in enumerate(plan.events):
        if e.arm == arm and e.kind == "tool_change":
            out.append(
                (
                    Key(e.time_s, i, 1),
                    Instant("tool_unlock", e.time_s, e.part, tool=e.tool, from_tool=e.from_tool),
                )
            )
            end = e.time_s + e.duration_s
            out.append((Key(end, i, 1), Instant("tool_lock", end, e.part, tool=e.tool,
                                                from_tool=e.from_tool)))  # fmt: skip
        elif e.arm == arm:
            what = (
                e.kind if e.kind not in TOOL_ON else ("tool_on" if TOOL_ON[e.kind] else "tool_off")
            )
            width = 0.0
            if timeline is not None and what == "tool_off":
                width = timeline.jaw_width(arm, e.time_s + 1e-6)  # open round it, no wider
            out.append((Key(e.time_s, i, 1), Instant(what, e.time_s, e.part, width_m=width)))
    if timeline is not None:
        for j, hold in enumerate(x for x in timeline.holds if x.arm == arm):
            t = timeline.opens_for(hold)
            width = timeline.jaw_width(arm, t + 1e-6) if t + 1e-6 < hold.start_s else 0.0
            if width > 0.0:
                key = Key(t, len(plan.events) + j, 1)
                out.append((key, Instant("open", t, hold.part, width_m=width)))
    # Instants within SAME_INSTANT_S are one moment, ordered by rank and phase
    # (as handover._clusters groups them).
    out.sort(key=lambda ki: ki[0].time_s)
    moment = [out[0][0].time_s] if out else []
    for (prev, _), (key, _) in zip(out, out[1:], strict=False):
        moment.append(moment[-1] if key.time_s - prev.time_s <= SAME_INSTANT_S else key.time_s)
    order = sorted(range(len(out)), key=lambda i: (moment[i], out[i][0].rank, out[i][0].phase))
    return [out[i] for i in order]


def _runs(samples: ArmSamples, n0: int, n1: int) -> list[Run]:
    runs: list[Run] = []
    for n in range(n0, n1):
        k = int(samples.piece[n])
        if runs and runs[-1].piece == k:
            runs[-1] = Run(k, runs[-1].n0, n + 1)
        else:
            runs.append(Run(k, n, n + 1))
    return runs


def arm_program(plan: Plan, arm: str, rate_hz: float, found: tuple[Handover, ...]) -> ArmProgram:
    samples = sample_arm(plan, arm, rate_hz)
    ops: list[Op] = []
    n = 0
    for key, instant in _instants(plan, arm, found):
        at = (
            0
            if key.time_s < 0
            else min(first_sample_after(instant.time_s, rate_hz), len(samples.times))
        )
        ops.extend(_runs(samples, n, at))
        ops.append(instant)
        n = max(n, at)
    ops.extend(_runs(samples, n, len(samples.times)))
    return ArmProgram(arm, samples, tuple(ops))


def programs(plan: Plan, rate_hz: float) -> tuple[tuple[ArmProgram, ...], tuple[Handover, ...]]:
    """Both arms' programs and their hand-overs, proven free of deadlock."""
    found = handovers(plan)
    progs = tuple(arm_program(plan, arm, rate_hz, found) for arm in sorted(plan.T_world_base))
    order = {
        p.arm: [op.handover for op in p.ops if isinstance(op, Instant) and op.handover >= 0]
        for p in progs
    }
    check_rendezvous(order, found)
    return progs, found
