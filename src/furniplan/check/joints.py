"""Each arm's joints within their limits and speeds, read from the plan's own records
(its waypoints, and the cell record's speed limits)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import LIMIT_RAD, SPEED_RAD_S
from furniplan.plan import Plan, Segment


def cell_speeds(plan: Plan) -> dict[str, NDArray[np.float64]]:
    """Arm → its joint speed limits (6,), rad/s, where the plan's cell record sets them
    (``limits.joint_speed_deg_s``), read from the record itself."""
    arms = (plan.cell or {}).get("arms", {})
    out = {}
    for name, rec in arms.items():
        speeds = (rec.get("limits") or {}).get("joint_speed_deg_s")
        if speeds is not None:
            out[name] = np.minimum(np.radians(np.asarray(speeds, dtype=float)), SPEED_RAD_S)
    return out


def joint_problems(
    segs: dict[str, list[Segment]],
    speeds: dict[str, NDArray[np.float64]] | None = None,
    slack: float = 1e-3,
) -> list[str]:
    """Each arm's waypoints within its joint limits, and its joint speeds between
    consecutive waypoints within the UR5's, or the cell's (``speeds``: arm → (6,)
    rad/s; ``slack``: relative round-off allowed); the first fault of each kind per
    arm and joint."""
    out: list[str] = []
    for arm, ss in segs.items():
        top = (speeds or {}).get(arm, SPEED_RAD_S)
        seen: set[tuple[str, int]] = set()
        for s in ss:
            over = np.abs(s.q) > LIMIT_RAD * (1.0 + slack)
            for k, j in zip(*np.nonzero(over), strict=True):
                if ("limit", int(j)) not in seen:
                    seen.add(("limit", int(j)))
                    out.append(
                        f"arm {arm} joint {j + 1} at {s.q[k, j]:.3f} rad, past its limit "
                        f"±{LIMIT_RAD[j]:.3f}, at {s.times[k]:.2f} s ({s.kind})"
                    )
            dt = np.diff(s.times)
            if len(dt) and dt.min() <= 0.0:
                out.append(f"arm {arm}: {s.kind} segment's times do not increase")
                continue
            speed = np.abs(np.diff(s.q, axis=0)) / dt[:, None]
            fast = speed > top * (1.0 + slack)
            for k, j in zip(*np.nonzero(fast), strict=True):
                if ("speed", int(j)) not in seen:
                    seen.add(("speed", int(j)))
                    out.append(
                        f"arm {arm} joint {j + 1} moves at {speed[k, j]:.2f} rad/s, past its "
                        f"{top[j]:.2f}, at {s.times[k]:.2f} s ({s.kind})"
                    )
    return out
