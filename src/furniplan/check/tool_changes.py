"""The checker's reading of tool changes (plan.json 3.2): each arm's tool at each
time, and whether each change happens where and as the plan's cell allows.

A ``tool_change`` event passes when the plan's own cell record gives the arm a tool
changer whose stand holds both tools; the arm carries the tool it leaves until then
(the one it started with, or took at its last change); it stays docked at least the
changer's ``change_s``, still, its flange at the dock (``stand_m``, within 1 mm)
pointing down, turned the stand's ``yaw_deg``; and it grips nothing meanwhile.
Everything is read from the plan's records, with the checker's own arm model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import HOME_Q, Arm
from furniplan.check.grips import Grip
from furniplan.check.replay import q_along
from furniplan.plan import Plan, Segment

DOCK_TOL_M = 1.0e-3
DOCK_TOL_RAD = 1.0e-3
_STILL_RAD = 1.0e-6
_SAMPLES = 21


class ToolArms:
    """Each arm with each tool it carries (spec → ``Arm``), and which it carries when."""

    def __init__(self, plan: Plan, arms: Mapping[str, Mapping[str, Arm]]) -> None:
        self.plan, self.arms = plan, arms

    def at(self, arm: str, t: float) -> Arm:
        """``arm`` with the tool it carries at time ``t``."""
        tools = self.arms[arm]
        spec = self.plan.tool_spec_at(arm, t)
        return tools[spec] if spec is not None and spec in tools else next(iter(tools.values()))

    def breaks(self) -> list[float]:
        """The times some arm's tool changes: the ends of the changes."""
        return sorted({e.time_s + e.duration_s for e in self.plan.tool_changes})

    def windows(self) -> list[tuple[float, float]]:
        """The plan's time cut where tools change: in each, every arm keeps one tool."""
        edges = [0.0, *self.breaks(), max(self.plan.duration_s, 0.0)]
        return [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a] or [
            (0.0, self.plan.duration_s)
        ]


def _specs(items: Sequence[Any]) -> list[str]:
    return [str(i if isinstance(i, str) else i.get("tool")) for i in items]


def change_problems(
    plan: Plan,
    arms: ToolArms,
    segs: Mapping[str, list[Segment]],
    grips: Sequence[Grip],
) -> list[str]:
    """A line per tool change that does not happen as the module says."""
    out: list[str] = []
    cell_arms = (plan.cell or {}).get("arms", {})
    carried = {a: plan.tool_spec_at(a, 0.0) for a in plan.T_world_base}
    for e in plan.tool_changes:
        at = f"arm {e.arm}'s tool change at {e.time_s:.2f} s"
        changer = cell_arms.get(e.arm, {}).get("tool_changer")
        if changer is None:
            out.append(f"{at}: the plan's cell gives the arm no tool changer")
            continue
        on_stand = _specs(changer.get("tools", []))
        for spec, what in ((e.from_tool, "leaves"), (e.tool, "takes")):
            if spec not in on_stand:
                out.append(f"{at}: it {what} {spec}, not a tool of its stand ({on_stand})")
        if carried.get(e.arm) not in (None, e.from_tool):
            out.append(f"{at}: it leaves {e.from_tool} but carries {carried[e.arm]}")
        carried[e.arm] = e.tool
        if e.duration_s + 1e-9 < float(changer.get("change_s", 0.0)):
            need = changer["change_s"]
            out.append(f"{at}: {e.duration_s:.2f} s docked, the changer takes {need} s")
        out += _docked(at, arms.at(e.arm, e.time_s), segs[e.arm], e.time_s, e.duration_s, changer)
        for g in grips:
            if g.arm == e.arm and g.t_on < e.time_s + e.duration_s and e.time_s < g.t_off:
                out.append(f"{at}: the arm grips part {g.part!r} meanwhile")
    return out


def _docked(
    at: str, arm: Arm, segs: list[Segment], t0: float, dt: float, changer: dict[str, Any]
) -> list[str]:
    """Whether the arm stands still at its dock from t0 for dt."""
    t = np.linspace(t0, t0 + dt, _SAMPLES)
    q = q_along(segs, t, HOME_Q)
    if np.abs(q - q[0]).max() > _STILL_RAD:
        return [f"{at}: the arm moves while it changes its tool"]
    F = arm.frames(q[0])[6]
    stand = np.asarray(changer["stand_m"], dtype=float)
    off = float(np.linalg.norm(F[:3, 3] - stand))
    yaw = np.radians(float(changer.get("yaw_deg", 0.0)))
    down = float(np.arccos(np.clip(-F[2, 2], -1.0, 1.0)))
    turn = abs(float(np.arctan2(F[1, 0], F[0, 0])) - yaw)
    turn = min(turn, 2 * np.pi - turn)
    out = []
    if off > DOCK_TOL_M:
        out.append(f"{at}: the flange is {off * 1e3:.1f} mm from the dock at {stand.tolist()}")
    if down > DOCK_TOL_RAD or turn > DOCK_TOL_RAD:
        out.append(
            f"{at}: the flange is {np.degrees(down):.2f}° off pointing down and turned "
            f"{np.degrees(turn):.2f}° from the stand's yaw"
        )
    return out


def window_times(times: NDArray[np.float64], window: tuple[float, float]) -> NDArray[np.float64]:
    """The sample times within ``window``, both ends included."""
    a, b = window
    return times[(times >= a) & (times <= b)]
