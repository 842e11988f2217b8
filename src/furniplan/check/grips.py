"""The grips of a plan: which arm holds which part from when to when, read from its
events, and how far apart a parallel gripper's pads stand at each time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import Arm
from furniplan.plan import Plan


@dataclass(frozen=True)
class Grip:
    """One grip: ``arm`` holds ``part`` from t_on to t_off (inf: never let go)."""

    part: str
    arm: str
    t_on: float
    t_off: float


def grips_of(plan: Plan) -> list[Grip] | str:
    """Grips from the events, in time order; a message when they are not
    well formed (an arm gripping two parts, an off without an on)."""
    holding: dict[str, tuple[str, float]] = {}
    out: list[Grip] = []
    for e in sorted(plan.events, key=lambda e: e.time_s):
        if e.kind == "grip":
            if e.arm in holding:
                return f"arm {e.arm} grips {e.part!r} at {e.time_s:.2f} s while holding another"
            holding[e.arm] = (e.part, e.time_s)
        elif e.kind == "ungrip":
            held = holding.pop(e.arm, None)
            if held is None or held[0] != e.part:
                return f"arm {e.arm} releases {e.part!r} at {e.time_s:.2f} s without holding it"
            out.append(Grip(e.part, e.arm, held[1], e.time_s))
    out += [Grip(p, a, t, np.inf) for a, (p, t) in holding.items()]
    return sorted(out, key=lambda g: g.t_on)


def grip_widths(plan: Plan, grips: list[Grip]) -> dict[str, list[tuple[float, float, float]]]:
    """Arm → (t_on, t_off, part width) of its grips, the width from the grasp recorded:
    the placing step's grasp for its own arm, else the width its "hold" event records
    (a regrasp by the other arm)."""
    placing = {(s.arm, s.part): s.grasp.width_m for s in plan.steps}
    out: dict[str, list[tuple[float, float, float]]] = {}
    for g in grips:
        held = [
            e.width_m
            for e in plan.events
            if e.kind == "hold" and (e.arm, e.part) == (g.arm, g.part) and e.width_m > 0
            and g.t_on <= e.time_s <= g.t_off
        ]  # fmt: skip
        w = held[0] if held else placing.get((g.arm, g.part), 0.0)
        out.setdefault(g.arm, []).append((g.t_on, g.t_off, w))
    return out


def width_at(widths: dict, arm: str, t: float, a: Arm) -> float:
    """Pads apart at time t: on the part while gripping, else open round the part of the
    grip before (or, before any, the first one)."""
    if a.jaws is None:
        return 0.0
    grips = widths.get(arm, [])
    last = None
    for t_on, t_off, w in grips:
        if t_on <= t <= t_off:
            return w
        if t_on <= t:
            last = w
    if last is None:
        last = grips[0][2] if grips else a.jaws.stroke - 2 * a.jaws.margin
    return min(last + 2 * a.jaws.margin, a.jaws.stroke)


def widths_along(widths: dict, arm: str, t: NDArray[np.float64], a: Arm) -> NDArray[np.float64]:
    """(n,) ``width_at`` at each time."""
    return np.array([width_at(widths, arm, float(ti), a) for ti in t])
