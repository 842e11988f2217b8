"""An arm's timeline in one placement: its segments laid end to end in time, each
motion timed by TOPP-RA where that is certified (slow near contact), else with a
stop at each corner."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan import phase_clock
from furniplan.grasps.grasp import Grasp
from furniplan.motion.joint_path import path_states
from furniplan.motion.timing import (
    TimedPath,
    ToolSpeeds,
    time_optimal,
    time_path,
    time_tool_line,
    time_waypoints,
)
from furniplan.plan import CARRIED_KINDS, Segment
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.cup_timing import cup_paced
from furniplan.two_arm.scene import ArmScene
from furniplan.two_arm.tool_moves import FREE_TOOL_SPEED_M_S, TOOL_SPEED_M_S


class Timeline:
    """Segments of one arm laid end to end in time. ``carried``: the part the arm places
    and its grasp, whose lift, carry and insertion are slowed where the cup's vacuum
    would not hold it (``cup_timing.py``)."""

    def __init__(
        self, motion: ArmMotion, arm: str, t0: float, carried: tuple[str, Grasp] | None = None
    ) -> None:
        self.motion, self.arm, self.t = motion, arm, t0
        self.carried = carried
        self.segments: list[Segment] = []

    @phase_clock.timed("timing")
    def line(
        self,
        kind: str,
        q: NDArray[np.float64],
        part: str | None,
        slow_m: tuple[float, float] | None = None,
    ) -> None:
        """Add the straight tool line through joint path q (k, 6). It keeps the slow tool
        speed where it is near contact: all of it, or (``slow_m``) its first and last
        so many metres, and up to the free tool speed between. Timing never moves a
        straight line's waypoints."""
        model = self.motion.problem.workcell.model_of(self.arm)
        v, a = model.max_speed_rad_s, model.max_accel_rad_s2
        tcp = self.motion.problem.kin[self.arm].tcp(q)[:, :3, 3]
        cap = model.max_tool_speed_m_s
        speed = TOOL_SPEED_M_S if cap is None else min(TOOL_SPEED_M_S, cap)
        timed = time_path(q, v, a, stop_at_corners=False, tcp=tcp, tcp_speed_m_s=speed)
        if self.motion.problem.config.timing == "toppra":
            better = time_waypoints(q, v, a, tcp=tcp, tcp_speed_m_s=speed)
            if slow_m is not None:
                free = FREE_TOOL_SPEED_M_S if cap is None else min(FREE_TOOL_SPEED_M_S, cap)
                speeds = ToolSpeeds(speed, free)
                fast = time_tool_line(q, v, a, tcp, _near_contact(tcp, slow_m), speeds)
                if fast is not None and (better is None or fast.duration_s < better.duration_s):
                    better = fast
            if better is not None and better.duration_s < timed.duration_s:
                timed = better
        self._add(kind, self._capped(timed), part)

    @phase_clock.timed("timing")
    def path(
        self,
        kind: str,
        q: NDArray[np.float64],
        part: str | None,
        scene: ArmScene,
        extra_radius_m: float = 0.0,
    ) -> None:
        """Add the joint path q (k, 6), timed by TOPP-RA along a spline when ``scene``
        certifies the spline's samples (``extra_radius_m``: how far the carried part
        reaches from the TCP), else stopping at its corners."""
        model = self.motion.problem.workcell.model_of(self.arm)
        v, a = model.max_speed_rad_s, model.max_accel_rad_s2
        timed = time_path(q, v, a, stop_at_corners=True, tcp=None, tcp_speed_m_s=None)
        if self.motion.problem.config.timing == "toppra" and len(q) > 2:
            better = time_optimal(q, v, a)
            if better is not None and not _certified(self.motion, self.arm, better.q, scene,
                                                     extra_radius_m):  # fmt: skip
                better = None
            if better is not None and better.duration_s < timed.duration_s:
                timed = better
        self._add(kind, self._capped(timed), part)

    def _capped(self, timed: TimedPath) -> TimedPath:
        """``timed`` slowed uniformly so that the TCP keeps the arm's tool speed cap
        between its samples (as the joints keep theirs); itself without a cap."""
        cap = self.motion.problem.workcell.model_of(self.arm).max_tool_speed_m_s
        if cap is None or len(timed.times) < 2:
            return timed
        tcp = self.motion.problem.kin[self.arm].tcp(timed.q)[:, :3, 3]
        speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / np.diff(timed.times)
        ratio = float(np.max(speed)) / cap
        return timed if ratio <= 1.0 else TimedPath(timed.times * ratio, timed.q)

    def _add(self, kind: str, timed: TimedPath, part: str | None) -> None:
        if len(timed.times) < 2:
            return
        if self.carried is not None and part == self.carried[0] and kind in CARRIED_KINDS:
            push = self.motion.problem.config.insert_push_n if kind == "insert" else 0.0
            timed = cup_paced(self.motion.problem, self.arm, self.carried, timed, push)
        self.segments.append(Segment(self.arm, kind, self.t + timed.times, timed.q, part))
        self.t += timed.duration_s

    def still(self, kind: str, q: NDArray[np.float64], part: str | None, until: float) -> None:
        if until - self.t <= 1e-9:
            return
        self.segments.append(
            Segment(self.arm, kind, np.array([self.t, until]), np.stack([q, q]), part)
        )
        self.t = until

    def wait(self, dt: float) -> None:
        self.t += dt


def _near_contact(
    tcp: NDArray[np.float64], slow_m: tuple[float, float] | None
) -> NDArray[np.bool_]:
    """(k,) bool: the waypoints of a tool line through TCP positions tcp (k, 3) within
    ``slow_m`` (start, end) metres of its ends along it (all of them for None)."""
    if slow_m is None:
        return np.ones(len(tcp), dtype=bool)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
    start, end = slow_m
    return ((start > 0.0) & (along <= start)) | ((end > 0.0) & (along >= along[-1] - end))


def _certified(
    motion: ArmMotion,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    extra_radius_m: float,
) -> bool:
    """Whether the polyline through q (k, 6) keeps the joint limits and is free in
    ``scene`` at the plan's motion resolution (all its states in one batch)."""
    model = motion.problem.workcell.model_of(arm)
    if np.any(q < model.lower_rad) or np.any(q > model.upper_rad):
        return False
    return scene.first_invalid(path_states(q, motion.resolution_rad(arm, extra_radius_m))) < 0
