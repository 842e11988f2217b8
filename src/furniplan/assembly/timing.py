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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

_SAMPLE_DT_S = 0.05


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
    sample_dt_s: float = _SAMPLE_DT_S,
) -> TimedPath:
    """Time the joint path ``q`` (k, 6), rest to rest.

    v_max, a_max: (6,) joint speed and acceleration limits.
    stop_at_corners: come to rest at every interior waypoint (sampled paths)
        instead of running one profile along the whole polyline.
    tcp: (k, 3) TCP positions at the waypoints, with ``tcp_speed_m_s`` a
        tool speed limit (straight tool lines).
    sample_dt_s: pieces with few waypoints get extra samples this far apart,
        so the timed samples follow the profile (the speed between two
        samples is their mean speed).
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
            t, qq = _densify(s, t, q[lo : hi + 1], sample_dt_s, accel)
        else:
            qq = q[lo : hi + 1]
        times.append(t0 + t[1:])
        qs.append(qq[1:])
        t0 += float(t[-1])
    out_t = np.concatenate(times)
    out_q = np.concatenate(qs)
    strictly = np.concatenate([[True], np.diff(out_t) > 1e-9])
    return TimedPath(out_t[strictly], out_q[strictly])
