"""Where one arm's next move waits on the other: hand-over points from the plan's timeline.

The plan times both arms on one clock. Wherever an arm *acts* (starts a
motion, or has a hold, release or tool event) at the same instant as the other
arm reaches a *milestone* (ends a motion, or has an event), the action depends
on the milestone: the placing arm may not move in before the other holds, a
holding arm may not let go before the other holds, an arm may not grip while
the other is still retracting from the shared space. Each such pair becomes a
hand-over: on the robot cell, a rendezvous of the two controllers through
digital I/O (the signalling arm raises its pin after its milestone; the
waiting arm waits for it before its action). A rendezvous re-aligns the two
clocks; between rendezvous each arm runs on its own timing.

Instants at one moment are ordered as the plan orders them: motion ends, then
events in the plan's order, then motion starts. Both programs meet their
hand-overs in that one global order, so they cannot deadlock
(``check_rendezvous`` proves it for the programs written).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from furniplan.errors import ConfigError
from furniplan.plan import Event, Plan

SAME_INSTANT_S = 1e-9
_START, _END = 10**9, -1  # order keys of motion starts (last) and ends (first) at one instant


@dataclass(frozen=True, order=True)
class Key:
    """Order of an instant: (time, rank, phase); phase 0 wait, 1 event, 2 signal."""

    time_s: float
    rank: int
    phase: int


@dataclass(frozen=True)
class Handover:
    """One rendezvous: ``waiter``'s action ``action`` waits for ``signaller``'s ``milestone``.

    index: position in the global order (0 is the start of both programs).
    signal_at, wait_at: where each program meets it.
    """

    index: int
    signaller: str
    waiter: str
    milestone: str
    action: str
    signal_at: Key
    wait_at: Key

    @property
    def time_s(self) -> float:
        return self.signal_at.time_s

    @property
    def label(self) -> str:
        return f"{self.milestone} -> {self.action}"


@dataclass(frozen=True)
class _Instant:
    time_s: float
    rank: int
    arm: str
    milestone: bool
    label: str


def _moves(q: np.ndarray) -> bool:
    return len(q) > 1 and bool(np.ptp(q, axis=0).max() > 1e-12)


def _instants(plan: Plan) -> list[_Instant]:
    out: list[_Instant] = []
    for arm in sorted(plan.T_world_base):
        for seg in plan.segments(arm):
            if _moves(np.asarray(seg.q)):
                out.append(_Instant(seg.start_s, _START, arm, False, f"{arm} {seg.kind}"))
                out.append(_Instant(seg.end_s, _END, arm, True, f"{arm} {seg.kind} done"))
    for i, e in enumerate(plan.events):
        label = f"{e.arm} {plan.event_words(e)}"
        out.append(_Instant(e.time_s, i, e.arm, False, label))
        out.append(_Instant(e.time_s, i, e.arm, True, label))
    return out


def _clusters(instants: list[_Instant]) -> list[list[_Instant]]:
    """Instants grouped by moment, each group on its first time, ordered within."""
    instants = sorted(instants, key=lambda x: x.time_s)
    groups: list[list[_Instant]] = []
    for x in instants:
        if groups and x.time_s - groups[-1][0].time_s <= SAME_INSTANT_S:
            groups[-1].append(_Instant(groups[-1][0].time_s, x.rank, x.arm, x.milestone, x.label))
        else:
            groups.append([x])
    return [sorted(g, key=lambda x: (x.rank, x.milestone)) for g in groups]


def handovers(plan: Plan) -> tuple[Handover, ...]:
    """The plan's hand-overs in global order; the first is both programs' start."""
    arms = sorted(plan.T_world_base)
    if len(arms) != 2:
        raise ConfigError(f"hand-overs need two arms; the plan has {', '.join(arms) or 'none'}")
    out = [Handover(0, arms[0], arms[1], "start", "start", Key(-1.0, 0, 2), Key(-1.0, 0, 0))]
    for group in _clusters(_instants(plan)):
        for waiter in arms:
            pending: _Instant | None = None  # the other arm's latest milestone not yet waited on
            for x in group:
                if x.arm != waiter and x.milestone:
                    pending = x
                elif x.arm == waiter and not x.milestone and pending is not None:
                    out.append(
                        Handover(
                            0,
                            pending.arm,
                            waiter,
                            pending.label,
                            x.label,
                            Key(pending.time_s, pending.rank, 2),
                            Key(x.time_s, x.rank, 0),
                        )
                    )
                    pending = None
    out += _releases_after_holds(plan, {h.wait_at for h in out})
    out[1:] = sorted(out[1:], key=lambda h: (h.signal_at, h.wait_at))
    return tuple(
        Handover(i, h.signaller, h.waiter, h.milestone, h.action, h.signal_at, h.wait_at)
        for i, h in enumerate(out)
    )


def _releases_after_holds(plan: Plan, waits: set[Key]) -> list[Handover]:
    """A hand-over for each release that follows the other arm's hold by some time, the
    part still held: the holder grips a placed part before the placing arm lets go, and
    on the cell that order must not rest on the two clocks agreeing (releases already
    waiting at their instant aside). A hold the other arm has let go of since keeps
    nothing up: pairing a release with it would make the holder wait at its long-past
    hold for the other's release, and the two programs meet their hand-overs crossed."""
    out = []
    for i, e in enumerate(plan.events):
        wait = Key(e.time_s, i, 0)
        if e.kind != "release" or wait in waits:
            continue
        holds = [(j, h) for j, h in enumerate(plan.events[:i])
                 if h.kind == "hold" and h.arm != e.arm and h.time_s < e.time_s
                 and not _let_go(plan.events[j + 1 : i], h.arm, h.part)]  # fmt: skip
        if holds:
            j, h = holds[-1]
            signal = Key(h.time_s, j, 2)
            labels = f"{h.arm} hold {h.part}", f"{e.arm} release {e.part}"
            out.append(Handover(0, h.arm, e.arm, *labels, signal, wait))
    return out


def _let_go(events: Sequence[Event], arm: str, part: str | None) -> bool:
    """Whether ``arm`` releases ``part`` among ``events``."""
    return any(e.kind == "release" and e.arm == arm and e.part == part for e in events)


def check_rendezvous(order: dict[str, list[int]], found: tuple[Handover, ...]) -> None:
    """Run both programs' hand-over sequences (arm → handover indices in program
    order) as rendezvous; raise ConfigError if they would deadlock or miss one."""
    pos = {arm: 0 for arm in order}
    while True:
        nxt = {arm: seq[pos[arm]] for arm, seq in order.items() if pos[arm] < len(seq)}
        if not nxt:
            return
        met = [h for h in set(nxt.values()) if list(nxt.values()).count(h) == len(order)]
        if not met:
            stuck = ", ".join(f"arm {a} at {found[h].label!r}" for a, h in sorted(nxt.items()))
            raise ConfigError(
                f"the hand-overs derived from the plan would deadlock ({stuck}); "
                "the plan's timeline orders them inconsistently: re-plan it"
            )
        for arm in nxt:
            pos[arm] += 1
