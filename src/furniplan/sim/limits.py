"""Joint limits along a plan: positions, speeds, and jumps between segments."""

from __future__ import annotations

import numpy as np

from furniplan.sim.arms import JOINT_LIMIT_RAD, JOINT_SPEED_RAD_S
from furniplan.sim.report import LimitViolation
from furniplan.sim.timeline import Timeline

JUMP_RAD = 1e-4  # a segment starting this far from where the arm is jumps


def limit_violations(timeline: Timeline) -> list[LimitViolation]:
    found: list[LimitViolation] = []
    limits = np.array(JOINT_LIMIT_RAD)
    for arm, segs in timeline.segments.items():
        prev_q = None
        for seg in segs:
            q = np.asarray(seg.q, dtype=float)
            times = np.asarray(seg.times, dtype=float)
            over = np.abs(q) > limits + 1e-9
            for i, j in zip(*np.nonzero(over), strict=False):
                found.append(
                    LimitViolation(
                        arm,
                        int(j) + 1,
                        "position",
                        float(times[i]),
                        timeline.step_at(float(times[i])),
                        float(q[i, j]),
                        float(limits[j]),
                    )
                )
            if len(times) > 1:
                speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
                i_max, j_max = np.unravel_index(np.argmax(speed), speed.shape)
                if speed[i_max, j_max] > JOINT_SPEED_RAD_S + 1e-9:
                    t = float(times[i_max])
                    found.append(
                        LimitViolation(
                            arm,
                            int(j_max) + 1,
                            "speed",
                            t,
                            timeline.step_at(t),
                            float(speed[i_max, j_max]),
                            JOINT_SPEED_RAD_S,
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
