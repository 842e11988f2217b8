"""Each arm's trajectory sampled on one uniform time grid, the form every export shares.

The plan's segments are piecewise linear in joint space; between segments an
arm stands still. Sample ``n`` is at ``t_n = n / rate``, from 0 until the
plan's end is covered. A segment longer than ``MAX_WAYPOINTS`` is cut into
pieces sharing their end waypoints, so a robot program's lists stay short;
the samples do not change.

The joints of each sample are ``PlanTimeline.q_at``'s: the last segment that
started at or before it, interpolated linearly and clipped to its ends (so a
gap holds the previous segment's last waypoint). The URScript export
evaluates exactly that formula on the controller, piece by piece (a piece
ends where the next starts, on a shared waypoint: the same numbers).

An instant (a tool event, a hand-over) at time ``t`` falls before the first
sample later than ``t``: that sample is the first to see it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import ConfigError
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline
from furniplan.robot.tool_specs import tool_from_dict

MAX_WAYPOINTS = 100  # per piece: lists of at most 600 joint values in a program
UR_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


@dataclass(frozen=True, eq=False)
class Piece:
    """A run of one segment's waypoints. times: (k,) s, increasing; q: (k, 6) rad."""

    index: int
    segment: int
    kind: str
    part: str | None
    times: NDArray[np.float64]
    q: NDArray[np.float64]

    @property
    def moves(self) -> bool:
        return bool(np.ptp(self.q, axis=0).max() > 1e-12) if len(self.q) > 1 else False


@dataclass(frozen=True, eq=False)
class ArmSamples:
    """One arm on the grid.

    times: (n,) s; q: (n, 6) rad; piece: (n,) index into ``pieces`` of the piece
    each sample comes from; tool_on: (n,) bool; held: (n,) the part on the tool
    ("" for none), all after the events before each sample; tool: (n,) the spec of
    the tool on the arm ("suction:30", "2f85"), the new one from the first sample
    after a tool change ends.
    """

    arm: str
    rate_hz: float
    times: NDArray[np.float64]
    q: NDArray[np.float64]
    piece: NDArray[np.int_]
    tool_on: NDArray[np.bool_]
    held: tuple[str, ...]
    pieces: tuple[Piece, ...]
    tool: tuple[str, ...]


def check_rate(rate_hz: float) -> float:
    if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 1000.0):
        raise ConfigError(
            f"--rate {rate_hz:g}: the sample rate is in Hz, from 1 to 1000 "
            "(125 for a UR5 of the CB series, 500 for an e-Series)"
        )
    return float(rate_hz)


def grid(duration_s: float, rate_hz: float) -> NDArray[np.float64]:
    """(n,) sample times n / rate, from 0 until ``duration_s`` is reached."""
    n = int(math.ceil(duration_s * rate_hz - 1e-9))
    return np.arange(n + 1) / rate_hz


def first_sample_after(t: float, rate_hz: float) -> int:
    """Index of the first grid sample strictly later than ``t``."""
    n = int(math.floor(t * rate_hz)) + 1
    while n > 0 and (n - 1) / rate_hz > t:
        n -= 1
    while n / rate_hz <= t:
        n += 1
    return n


def pieces_of(plan: Plan, arm: str) -> tuple[Piece, ...]:
    """The arm's segments in time order, each cut into runs of at most MAX_WAYPOINTS."""
    out: list[Piece] = []
    for s, seg in enumerate(plan.segments(arm)):
        times, q = np.asarray(seg.times, float), np.asarray(seg.q, float).reshape(-1, 6)
        step = MAX_WAYPOINTS - 1
        for i0 in range(0, max(len(times) - 1, 1), step):
            i1 = min(i0 + MAX_WAYPOINTS, len(times))
            out.append(Piece(len(out), s, seg.kind, seg.part, times[i0:i1], q[i0:i1]))
    return tuple(out)


def sample_arm(plan: Plan, arm: str, rate_hz: float) -> ArmSamples:
    """The arm's joints and tool on the plan's grid."""
    times = grid(plan.duration_s, rate_hz)
    pieces = pieces_of(plan, arm)
    if not pieces:
        raise ConfigError(f"arm {arm} has no motion in the plan: nothing to export for it")
    starts = np.array([p.times[0] for p in pieces])
    which = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, None)
    timeline = PlanTimeline(plan)
    q = timeline.q_at(arm, times)
    tool_on = np.zeros(len(times), dtype=bool)
    held = [""] * len(times)
    for t, on, part in timeline.tool_events(arm):
        n = first_sample_after(t, rate_hz)
        tool_on[n:] = on
        held[n:] = [part if on else ""] * (len(times) - n)
    tool = [tool_from_dict(plan.tool_at(arm, 0.0)).spec] * len(times)
    for e in plan.tool_changes:
        if e.arm == arm:
            n = first_sample_after(e.time_s + e.duration_s, rate_hz)
            tool[n:] = [e.tool] * (len(times) - n)
    return ArmSamples(arm, rate_hz, times, q, which, tool_on, tuple(held), pieces, tuple(tool))
