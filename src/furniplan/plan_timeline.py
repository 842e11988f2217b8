"""A plan read as functions of time: where each arm is, which part each holds, how far
its jaws open (``PlanTimeline``). The replay page, the MuJoCo replay and the robot
exports all read a plan through it, so they see the same arm at the same time.

Segments interpolate their joint waypoints linearly in time; between segments
an arm stays where its last segment ended; before its first, where that one
starts. The joints at time t are those of the last segment started at or before
t: with waypoint k the last at or before t (0 before the first, at most the one
before last) and w = (t - T[k]) / (T[k+1] - T[k]) clipped to [0, 1],
q = (1 - w) Q[k] + w Q[k+1] (each waypoint exactly at its own time), the
operations the URScript export runs on the controller. An arm holds a part over
the closed span of its segments whose ``part`` is set; back-to-back segments
holding the same part are one hold.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.plan import Plan, Segment

TOOL_ON = {"grip": True, "ungrip": False}
"""The tool event kinds, and whether each leaves the tool gripping."""


def waypoint_q(
    times: NDArray[np.float64], q: NDArray[np.float64], t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n, 6) the joints of waypoints ``times`` (k,), ``q`` (k, 6) at times ``t`` (n,),
    clipped to the ends (the module's formula)."""
    if len(times) == 1:
        return np.repeat(q[:1], len(t), axis=0)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    w = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0)
    return (1.0 - w[:, None]) * q[k] + w[:, None] * q[k + 1]


REST_Q = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])  # upright, clear of the cell


@dataclass(frozen=True, eq=False)
class Hold:
    """One arm holding one part from ``start_s`` to ``end_s`` (its tool gripping).

    T_part_tcp: (4, 4) the grasp of the step that places the part (a later hold,
        a regrasp, grips it elsewhere: the replay finds where).
    """

    part: str
    arm: str
    start_s: float
    end_s: float
    T_part_tcp: NDArray[np.float64]


class PlanTimeline:
    """The plan's arm motions and holds; ``problems`` lists what makes it unreadable."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.arms = sorted(plan.T_world_base)
        self.problems: list[str] = []
        self.segments: dict[str, tuple[Segment, ...]] = {a: plan.segments(a) for a in self.arms}
        for step in plan.steps:
            for seg in step.segments:
                if seg.arm not in plan.T_world_base:
                    self.problems.append(f"step {step.index}: segment for unknown arm {seg.arm!r}")
        for arm, segs in self.segments.items():
            for seg in segs:
                if seg.q.shape != (len(seg.times), 6) or np.any(np.diff(seg.times) <= 0):
                    self.problems.append(
                        f"arm {arm} {seg.kind} segment at {seg.start_s:.2f} s: times must "
                        f"increase strictly and q be (k, 6), got q {seg.q.shape}"
                    )
            for s0, s1 in zip(segs, segs[1:], strict=False):
                if s1.start_s < s0.end_s - 1e-9:
                    self.problems.append(
                        f"arm {arm}: {s1.kind} segment starts at {s1.start_s:.2f} s before "
                        f"its {s0.kind} segment ends at {s0.end_s:.2f} s"
                    )
        self.holds = self._holds()
        # The placing step's grasp width, for its own arm's holds.
        self._widths = {(step.arm, step.part): step.grasp.width_m for step in plan.steps}
        self._starts = {a: [seg.start_s for seg in segs] for a, segs in self.segments.items()}
        # Waypoint times as lists, for bisection: ``q`` is asked at every replay sample.
        self._times = {a: [seg.times.tolist() for seg in segs] for a, segs in self.segments.items()}

    def _holds(self) -> tuple[Hold, ...]:
        grasp = {step.part: step.grasp.T_part_tcp for step in self.plan.steps}
        holds: list[Hold] = []
        for arm, segs in self.segments.items():
            current: Hold | None = None
            for seg in segs:
                if current is not None and seg.part == current.part:
                    current = Hold(
                        current.part, arm, current.start_s, seg.end_s, current.T_part_tcp
                    )
                    continue
                if current is not None:
                    holds.append(current)
                    current = None
                if seg.part is not None:
                    if seg.part not in grasp:
                        self.problems.append(
                            f"arm {arm} holds part {seg.part!r}, which no step places"
                        )
                        continue
                    current = Hold(seg.part, arm, seg.start_s, seg.end_s, grasp[seg.part])
            if current is not None:
                holds.append(current)
        holds.sort(key=lambda h: h.start_s)
        home = self.home_s()
        by_part: dict[str, Hold] = {}
        for h in holds:
            prev = by_part.get(h.part)
            # Two arms grip a part at once only to hand the hold over, once it is home.
            if prev is not None and h.start_s < prev.end_s and h.start_s < home[h.part] - 1e-9:
                self.problems.append(
                    f"part {h.part!r} is held by arm {prev.arm} and arm {h.arm} at once "
                    "before it is home"
                )
            by_part[h.part] = h
        return tuple(holds)

    def home_s(self) -> dict[str, float]:
        """Part → when its placing arm's last insert motion ends (its step's end when it
        has none)."""
        home = {}
        for step in self.plan.steps:
            ends = [s.end_s for s in step.segments if s.arm == step.arm and s.kind == "insert"]
            home[step.part] = max(ends, default=step.end_s)
        return home

    def q(self, arm: str, t: float) -> NDArray[np.float64]:
        """(6,) joint angles of ``arm`` at time ``t``: ``q_at``'s, number for number,
        without its arrays (the replay asks one time at a time)."""
        segs = self.segments[arm]
        if not segs:
            return REST_Q.copy()
        k = bisect.bisect_right(self._starts[arm], t) - 1
        if k < 0:
            return np.array(segs[0].q[0], dtype=float)
        seg, times = segs[k], self._times[arm][k]
        if t >= times[-1]:
            return np.array(seg.q[-1], dtype=float)
        i = bisect.bisect_right(times, t) - 1
        w = (t - times[i]) / (times[i + 1] - times[i])
        return (1.0 - w) * seg.q[i] + w * seg.q[i + 1]

    def q_at(self, arm: str, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, 6) joint angles of ``arm`` at ``times`` (n,); ``REST_Q`` for an arm
        that never moves."""
        segs = self.segments[arm]
        times = np.asarray(times, dtype=float)
        if not segs:
            return np.tile(REST_Q, (len(times), 1))
        which = np.clip(np.searchsorted(self._starts[arm], times, side="right") - 1, 0, None)
        out = np.empty((len(times), 6))
        for k in np.unique(which):
            mask = which == k
            seg = segs[int(k)]
            out[mask] = waypoint_q(seg.times, seg.q, times[mask])
        return out

    def tool_events(self, arm: str) -> list[tuple[float, bool, str]]:
        """(time s, gripping after it, part) of ``arm``'s tool events, in time order."""
        return [
            (e.time_s, TOOL_ON[e.kind], e.part)
            for e in self.plan.events
            if e.arm == arm and e.kind in TOOL_ON
        ]

    def jaw_width(self, arm: str, t: float) -> float:
        """Pads apart (metres) of ``arm``'s parallel jaws at time t: closed on the part
        (its grasp width) while holding it; else open by the tool's margin round a
        part, as the planner modelled them: round the part let go of while releasing,
        retracting and moving away (home), round the next part from the transit that
        brings the arm to it (the segment just before its approach) on. 0 for a
        suction cup (the tool on the arm at t, in a plan with tool changes)."""
        rec = self.plan.tool_at(arm, t)
        if rec.get("kind") != "parallel":
            return 0.0
        margin, stroke = float(rec.get("open_margin_m", 0.005)), float(rec["stroke_m"])  # type: ignore[arg-type]
        holds = [h for h in self.holds if h.arm == arm]
        if self.plan.arm_tools:  # tool changes: the holds of this tool alone
            spec = self.plan.tool_spec_at(arm, t)
            holds = [h for h in holds if self.plan.tool_spec_at(arm, h.start_s) == spec]
        last = None
        for h in holds:
            if h.start_s <= t <= h.end_s:
                return self.hold_width(h)
            if h.start_s > t:
                if last is None or t >= self.opens_for(h):
                    last = self.hold_width(h)
                break
            last = self.hold_width(h)
        if last is None:
            last = stroke - 2 * margin
        return min(last + 2 * margin, stroke)

    def opens_for(self, h: Hold) -> float:
        """When ``h``'s arm opens its jaws round ``h``'s part: the start of the approach
        that ends at the hold, or of the transit just before that approach."""
        segs = self.segments[h.arm]
        k = bisect.bisect_right(self._starts[h.arm], h.start_s - 1e-9) - 1
        start = h.start_s
        for kind in ("approach", "transit"):
            if k < 0 or segs[k].kind != kind or segs[k].end_s > start + 1e-6:
                break
            start = segs[k].start_s
            k -= 1
        return start

    def hold_width(self, h: Hold) -> float:
        """The part's width between the pads during hold ``h``: the width its "hold"
        event records (a regrasp), else the placing step's grasp width."""
        for e in self.plan.events:
            if (e.kind == "hold" and e.arm == h.arm and e.part == h.part and e.width_m > 0.0
                    and h.start_s - 1e-6 <= e.time_s <= h.end_s + 1e-6):  # fmt: skip
                return e.width_m
        return self._widths.get((h.arm, h.part), 0.0)

    def breakpoints(self) -> NDArray[np.float64]:
        """(n,) every waypoint time and step boundary, sorted, from 0."""
        times = [0.0]
        for segs in self.segments.values():
            for seg in segs:
                times.extend(np.asarray(seg.times, dtype=float).tolist())
        for step in self.plan.steps:
            times.extend([step.start_s, step.end_s])
        return np.unique(np.array(times))

    def step_at(self, t: float) -> int | None:
        for step in self.plan.steps:
            if step.start_s <= t <= step.end_s:
                return step.index
        return None
