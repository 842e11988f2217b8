"""Joint limits along a plan: positions, speeds, and jumps between segments."""

from __future__ import annotations

import numpy as np

from furniplan.plan_timeline import PlanTimeline
from furniplan.sim.arms import UR_MODELS, URGeometry
from furniplan.sim.report import LimitViolation

JUMP_RAD = 1e-4  # a segment starting this far from where the arm is jumps


def limit_violations(
    timeline: PlanTimeline, geometry: URGeometry | None = None
) -> list[LimitViolation]:
    """Each arm's joints beyond its limits (``geometry``'s: the cell's, else the maker's
    for its model; default a UR5's), faster than its model's speeds, or jumping."""
    found: list[LimitViolation] = []
    geometry = UR_MODELS["ur5"] if geometry is None else geometry
    for arm, segs in timeline.segments.items():
        lim = geometry.limits(arm)
        lower, upper = np.array(lim.lower), np.array(lim.upper)
        max_speed = np.array(lim.speed)
        prev_q = None
        for seg in segs:
            q = np.asarray(seg.q, dtype=float)
            times = np.asarray(seg.times, dtype=float)
            over = (q > upper + 1e-9) | (q < lower - 1e-9)
            for i, j in zip(*np.nonzero(over), strict=False):
                bound = upper[j] if q[i, j] > upper[j] else lower[j]
                found.append(
                    LimitViolation(
                        arm,
                        int(j) + 1,
                        "position",
                        float(times[i]),
                        timeline.step_at(float(times[i])),
                        float(q[i, j]),
                        float(bound),
                    )
                )
            if len(times) > 1:
                speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
                ratio = speed / max_speed
                i_max, j_max = np.unravel_index(np.argmax(ratio), speed.shape)
                if speed[i_max, j_max] > max_speed[j_max] + 1e-9:
                    t = float(times[i_max])
                    found.append(
                        LimitViolation(
                            arm,
                            int(j_max) + 1,
                            "speed",
                            t,
                            timeline.step_at(t),
                            float(speed[i_max, j_max]),
                            float(max_speed[j_max]),
                        )
                    )
            if prev_q is not None:
                jump = np.abs(q[0] - prev_q)
                if jump.max() > JUMP_RAD:
                    j = int(np.argmax(jump))
                    found.append(
                        LimitViolation(
                            arm,
                            j + 1,
                            "jump",
                            seg.start_s,
                            timeline.step_at(seg.start_s),
                            float(jump[j]),
                            JUMP_RAD,
                        )
                    )
            prev_q = q[-1]
    return found
