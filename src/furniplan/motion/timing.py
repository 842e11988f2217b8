"""Time-parameterise joint paths within the arm's speed and acceleration limits.

A path is a polyline in joint space. Each piece of it (the whole path, or
each edge when the path stops at its corners) gets a trapezoidal profile in a
path parameter ``s`` measured in seconds at full speed: an edge of joint step
``dq`` is ``ds = max_j |dq_j| / v_j`` long (and at least ``|dx| / v_tcp`` for
a TCP step ``dx`` when a tool speed is given). With ``ds/dt <= 1`` every
joint keeps ``|dq_j/dt| <= v_j``; with ``d2s/dt2 <= min_j a_j / v_j`` it keeps
``|d2q_j/dt2| <= a_j`` between corners, since ``|dq_j/ds| <= v_j``.

Sharp corners (sampled joint paths) are passed at rest; the fine polylines of
straight tool lines are one piece, their corners being tiny.

``time_tool_line`` times a straight tool line slowly only near contact: each
stretch (near contact or not) gets a TOPP-RA profile of its own, joined at the
slow tool speed; the waypoints stay where they are.

``time_optimal`` instead runs TOPP-RA (``toppra``) along a cubic spline
through the waypoints and samples it: the samples are a new geometry, which
the caller certifies before using it (``placement``), and the corner stops
go away.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.motion import toppra_import

toppra = toppra_import.load()  # with its submodules ``algorithm`` and ``constraint``

_SAMPLE_DT_S = 0.05
_TOPP_GRIDPOINTS = 100
_TOPP_SLACK = 0.95
"""TOPP-RA keeps the limits at its grid points; this share of them leaves room
between (the samples are checked against the full limits, and slowed if need be)."""

TCP_ACCEL_M_S2 = 1.2
"""Largest tool acceleration along straight tool lines (UR's default for linear moves, with
its default speed 0.25 m/s)."""

FREE_ACCEL = 1.0e3
"""Tool acceleration bound away from contact: in effect none, the joints' limits bind."""

logging.getLogger("toppra").setLevel(logging.ERROR)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A timed joint path.

    times: (k,) float, seconds from the path's start, strictly increasing, times[0] = 0.
    q: (k, 6) float, radians.
    """

    times: NDArray[np.float64]
    q: NDArray[np.float64]

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])


def _trapezoid_times(s: NDArray[np.float64], a: float) -> NDArray[np.float64]:
    """Times at path positions ``s`` (increasing, s[0] = 0) of a rest-to-rest trapezoid
    in s with top speed 1 and acceleration ``a``."""
    total = float(s[-1])
    if total <= 0.0:
        return np.zeros_like(s)
    t_acc = 1.0 / a
    s_acc = 0.5 * a * t_acc**2
    if 2.0 * s_acc >= total:  # triangle: never reaches full speed
        half = 0.5 * total
        t_half = np.sqrt(2.0 * half / a)
        first = np.sqrt(2.0 * np.minimum(s, half) / a)
        rest = np.maximum(total - s, 0.0)
        second = 2.0 * t_half - np.sqrt(2.0 * np.minimum(rest, half) / a)
        return np.where(s <= half, first, second)
    t_cruise = (total - 2.0 * s_acc) / 1.0
    t_total = 2.0 * t_acc + t_cruise
    out = np.empty_like(s)
    up = s <= s_acc
    down = s >= total - s_acc
    mid = ~(up | down)
    out[up] = np.sqrt(2.0 * s[up] / a)
    out[mid] = t_acc + (s[mid] - s_acc)
    out[down] = t_total - np.sqrt(2.0 * np.maximum(total - s[down], 0.0) / a)
    return out


def _path_lengths(
    q: NDArray[np.float64],
    v_max: NDArray[np.float64],
    tcp: NDArray[np.float64] | None,
    tcp_speed_m_s: float | None,
) -> NDArray[np.float64]:
    """(k-1,) path-parameter length of each edge, seconds at full speed."""
    ds = np.max(np.abs(np.diff(q, axis=0)) / v_max, axis=1)
    if tcp is not None and tcp_speed_m_s is not None:
        ds = np.maximum(ds, np.linalg.norm(np.diff(tcp, axis=0), axis=1) / tcp_speed_m_s)
    return ds


def _trapezoid_positions(t: NDArray[np.float64], total: float, a: float) -> NDArray[np.float64]:
    """Path positions at times ``t`` of the profile of ``_trapezoid_times`` (its inverse)."""
    t_acc = 1.0 / a
    if a * t_acc**2 >= total:  # triangle
        t_half = np.sqrt(total / a)
        t_end = 2.0 * t_half
        up = 0.5 * a * np.minimum(t, t_half) ** 2
        left = np.maximum(t_end - t, 0.0)
        down = total - 0.5 * a * np.minimum(left, t_half) ** 2
        return np.where(t <= t_half, up, down)
    s_acc = 0.5 * a * t_acc**2
    t_end = 2.0 * t_acc + (total - 2.0 * s_acc)
    out = np.where(t <= t_acc, 0.5 * a * t**2, s_acc + (t - t_acc))
    late = t >= t_end - t_acc
    out[late] = total - 0.5 * a * np.maximum(t_end - t[late], 0.0) ** 2
    return np.clip(out, 0.0, total)


def _densify(
    s: NDArray[np.float64], t: NDArray[np.float64], q: NDArray[np.float64], dt: float, a: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Add samples of one piece so no two are more than ``dt`` apart (q linear in s per edge)."""
    total = float(t[-1])
    if total <= 0.0:
        return t[:1], q[:1]
    extra = np.linspace(0.0, total, max(2, int(np.ceil(total / dt)) + 1))
    tt = np.union1d(t, extra)
    s_new = _trapezoid_positions(tt, float(s[-1]), a)
    s_new[np.searchsorted(tt, t)] = s  # the waypoints exactly
    q_new = np.stack([np.interp(s_new, s, q[:, j]) for j in range(q.shape[1])], axis=1)
    return tt, q_new


def time_path(
    q: NDArray[np.float64],
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    *,
    stop_at_corners: bool,
    tcp: NDArray[np.float64] | None = None,
    tcp_speed_m_s: float | None = None,
) -> TimedPath:
    """Time the joint path ``q`` (k, 6), rest to rest.

    v_max, a_max: (6,) joint speed and acceleration limits.
    stop_at_corners: come to rest at every interior waypoint (sampled paths)
        instead of running one profile along the whole polyline.
    tcp: (k, 3) TCP positions at the waypoints, with ``tcp_speed_m_s`` a
        tool speed limit (straight tool lines).
    Pieces with few waypoints get extra samples ``_SAMPLE_DT_S`` apart, so the
    timed samples follow the profile (the speed between two samples is their
    mean speed).
    """
    q = np.asarray(q, dtype=float)
    v_max = np.asarray(v_max, dtype=float)
    accel = float(np.min(np.asarray(a_max, dtype=float) / v_max))
    keep = np.concatenate([[True], np.any(np.abs(np.diff(q, axis=0)) > 0.0, axis=1)])
    q = q[keep]
    tcp = None if tcp is None else np.asarray(tcp, dtype=float)[keep]
    if len(q) == 1:
        return TimedPath(np.zeros(1), q.copy())
    ds = _path_lengths(q, v_max, tcp, tcp_speed_m_s)
    pieces = [(i, i + 1) for i in range(len(q) - 1)] if stop_at_corners else [(0, len(q) - 1)]
    times: list[NDArray[np.float64]] = [np.zeros(1)]
    qs: list[NDArray[np.float64]] = [q[:1]]
    t0 = 0.0
    for lo, hi in pieces:
        s = np.concatenate([[0.0], np.cumsum(ds[lo:hi])])
        t = _trapezoid_times(s, accel)
        if hi - lo < 8:
            t, qq = _densify(s, t, q[lo : hi + 1], _SAMPLE_DT_S, accel)
        else:
            qq = q[lo : hi + 1]
        times.append(t0 + t[1:])
        qs.append(qq[1:])
        t0 += float(t[-1])
    out_t = np.concatenate(times)
    out_q = np.concatenate(qs)
    strictly = np.concatenate([[True], np.diff(out_t) > 1e-9])
    return TimedPath(out_t[strictly], out_q[strictly])


def _constraints(v: NDArray[np.float64], a: NDArray[np.float64]) -> list:
    """TOPP-RA's velocity and acceleration constraints for the limits v, a (n,): made
    once per limits (they hold only them; making one formats each limit for its
    description, a cost per timed path otherwise)."""
    key = (np.asarray(v, dtype=float).tobytes(), np.asarray(a, dtype=float).tobytes())
    known = _CONSTRAINTS.get(key)
    if known is None:
        known = _CONSTRAINTS[key] = (
            toppra.constraint.JointVelocityConstraint(np.array(v, dtype=float)),
            toppra.constraint.JointAccelerationConstraint(np.array(a, dtype=float)),
        )
        if len(_CONSTRAINTS) > 256:  # limits vary with tool speeds only: a few per plan
            _CONSTRAINTS.pop(next(iter(_CONSTRAINTS)))
    return list(known)


_CONSTRAINTS: dict[tuple[bytes, bytes], tuple] = {}


def time_optimal(
    q: NDArray[np.float64],
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    *,
    sample_dt_s: float = _SAMPLE_DT_S,
) -> TimedPath | None:
    """A time-optimal timing, rest to rest, of a cubic spline through the waypoints
    q (k, 6) (clamped: it leaves and ends at rest), sampled every ``sample_dt_s``;
    None when TOPP-RA finds none. The samples' mean speeds keep ``v_max``."""
    q = np.asarray(q, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(q, axis=0), axis=1) > 1e-9])
    q = q[keep]
    if len(q) < 2:
        return None
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, q, bc_type="clamped")
    constraints = _constraints(_TOPP_SLACK * np.asarray(v_max, float),
                               _TOPP_SLACK * np.asarray(a_max, float))  # fmt: skip
    grid = np.linspace(0.0, s[-1], max(_TOPP_GRIDPOINTS, len(q) * 4))
    instance = toppra.algorithm.TOPPRA(
        constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    trajectory = instance.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        return None
    duration = float(trajectory.duration)
    times = np.linspace(0.0, duration, max(2, int(np.ceil(duration / sample_dt_s)) + 1))
    samples = np.asarray(trajectory(times), dtype=float)
    samples[0], samples[-1] = q[0], q[-1]
    # A uniform slow-down where a sample step would exceed a joint's speed.
    ratio = float(np.max(np.abs(np.diff(samples, axis=0)) / (np.diff(times)[:, None] * v_max)))
    return TimedPath(times * max(1.0, ratio), samples)


def time_waypoints(
    q: NDArray[np.float64],
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    *,
    tcp: NDArray[np.float64] | None = None,
    tcp_speed_m_s: float | None = None,
    tcp_accel_m_s2: float = TCP_ACCEL_M_S2,
) -> TimedPath | None:
    """Times for the waypoints q (k, 6) of a fine polyline (a straight tool line),
    rest to rest, from TOPP-RA's time-optimal speed profile along a spline through
    them; the geometry stays the polyline's. tcp: (k, 3) TCP positions, whose path
    keeps ``tcp_speed_m_s`` and ``tcp_accel_m_s2`` (a seventh coordinate, the
    distance the TCP has come). None when TOPP-RA finds no profile."""
    q = np.asarray(q, dtype=float)
    rows = [q]
    v, a = [np.asarray(v_max, float)], [np.asarray(a_max, float)]
    if tcp is not None and tcp_speed_m_s is not None:
        along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
        rows.append(along[:, None])
        v.append(np.array([tcp_speed_m_s]))
        a.append(np.array([tcp_accel_m_s2]))
    aug = np.hstack(rows)
    step = np.linalg.norm(np.diff(aug, axis=0), axis=1)
    keep = np.concatenate([[True], step > 1e-12])
    aug, q = aug[keep], q[keep]
    if len(q) < 2:
        return None
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(aug, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, aug, bc_type="clamped")
    constraints = _constraints(_TOPP_SLACK * np.concatenate(v), _TOPP_SLACK * np.concatenate(a))
    instance = toppra.algorithm.TOPPRA(
        constraints, path, gridpoints=s, parametrizer="ParametrizeConstAccel"
    )
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    times = _grid_times(s, sd)
    if times is None:
        return None
    # A uniform slow-down where a step's mean speed would exceed a limit.
    speeds = np.abs(np.diff(aug, axis=0)) / np.diff(times)[:, None]
    ratio = float(np.max(speeds / np.concatenate(v)))
    return TimedPath(times * max(1.0, ratio), q)


def _grid_times(
    s: NDArray[np.float64], sd: NDArray[np.float64] | None
) -> NDArray[np.float64] | None:
    """Times at the grid points ``s`` of TOPP-RA's path speeds ``sd`` (each step at its
    mean speed), or None when TOPP-RA found no profile."""
    if sd is None or not np.all(np.isfinite(sd)):
        return None
    mean = 0.5 * (sd[1:] + sd[:-1])
    if np.any(mean <= 0.0):
        return None
    return np.concatenate([[0.0], np.cumsum(np.diff(s) / mean)])


@dataclass(frozen=True)
class ToolSpeeds:
    """A straight tool line's limits: ``slow_m_s`` and ``slow_accel_m_s2`` near
    contact, ``free_m_s`` elsewhere."""

    slow_m_s: float
    free_m_s: float
    slow_accel_m_s2: float = TCP_ACCEL_M_S2


def time_tool_line(
    q: NDArray[np.float64],
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    tcp: NDArray[np.float64],
    slow: NDArray[np.bool_],
    speeds: ToolSpeeds,
) -> TimedPath | None:
    """Times for the waypoints q (k, 6) of a straight tool line through TCP positions
    tcp (k, 3), rest to rest: within the joint limits everywhere; on the stretches
    near contact (``slow``: (k,) bool, an edge counting as near when one of its ends
    is) within ``speeds.slow_m_s`` and ``speeds.slow_accel_m_s2`` too; elsewhere
    within ``speeds.free_m_s``. Each stretch gets TOPP-RA's profile of its own, the tool
    crossing from one to the next at the slow speed. The geometry stays the
    polyline's. None when some stretch has no such profile (the caller then times
    the whole line slowly)."""
    q = np.asarray(q, dtype=float)
    tcp = np.asarray(tcp, dtype=float)
    near = np.asarray(slow, dtype=bool)
    edge_slow = near[1:] | near[:-1]
    if len(q) < 2:
        return None
    cuts = [0, *(np.flatnonzero(np.diff(edge_slow.astype(np.int8))) + 1).tolist(), len(q) - 1]
    cross = _TOPP_SLACK * speeds.slow_m_s
    times = [np.zeros(1)]
    t0 = 0.0
    for k, (lo, hi) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        is_slow = bool(edge_slow[lo])
        tool = (
            (speeds.slow_m_s, speeds.slow_accel_m_s2) if is_slow else (speeds.free_m_s, FREE_ACCEL)
        )
        ends = (0.0 if k == 0 else cross, 0.0 if hi == len(q) - 1 else cross)
        t = _time_stretch(q[lo : hi + 1], tcp[lo : hi + 1], v_max, a_max, tool, ends)
        if t is None:
            return None
        times.append(t0 + t[1:])
        t0 += float(t[-1])
    out = np.concatenate(times)
    if np.any(np.diff(out) <= 0.0):
        return None
    return TimedPath(out, q)


def _time_stretch(
    q: NDArray[np.float64],
    tcp: NDArray[np.float64],
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    tool: tuple[float, float],
    ends: tuple[float, float],
) -> NDArray[np.float64] | None:
    """(k,) times at the waypoints of one stretch of a tool line, within the tool's
    (speed, acceleration) ``tool``, from tool speed ``ends[0]`` to ``ends[1]``; None
    when TOPP-RA finds none or it would need slowing down after all (which would
    break the speed at the stretch's ends)."""
    tcp_speed_m_s, tcp_accel_m_s2 = tool
    start_m_s, end_m_s = ends
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
    aug = np.hstack([q, along[:, None]])
    if np.any(np.linalg.norm(np.diff(aug, axis=0), axis=1) <= 1e-12):
        return None
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(aug, axis=0), axis=1))])
    v = np.concatenate([np.asarray(v_max, float), [tcp_speed_m_s]])
    a = np.concatenate([np.asarray(a_max, float), [tcp_accel_m_s2]])
    # Not clamped: the path's rate at its ends is the tool's, not zero.
    path = toppra.SplineInterpolator(s, aug, bc_type="natural")
    constraints = _constraints(_TOPP_SLACK * v, _TOPP_SLACK * a)
    instance = toppra.algorithm.TOPPRA(
        constraints, path, gridpoints=s, parametrizer="ParametrizeConstAccel"
    )
    # Tool speed -> path speed: the tool coordinate's rate along s at that end.
    rate = np.asarray(path(np.array([s[0], s[-1]]), 1), dtype=float)[:, -1]
    if np.any(rate <= 1e-9):
        return None
    _, sd, _ = instance.compute_parameterization(start_m_s / rate[0], end_m_s / rate[1])
    times = _grid_times(s, sd)
    if times is None:
        return None
    speeds = np.abs(np.diff(aug, axis=0)) / np.diff(times)[:, None]
    if float(np.max(speeds / v)) > 1.0:
        return None
    return times
