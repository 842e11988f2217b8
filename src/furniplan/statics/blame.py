"""Which part cannot be held when a stage does not stay put, and how it moves.

Suspects: a phase-one LP gives every equilibrium row a slack both ways and finds the
contact forces that leave the least slack, each part's slack counted relative to what
holding it takes (its weight and the loads on it); the larger a part's share, the likelier
it moves (``statics.check`` then names the first suspect that moves even with the others
held). How it moves: it slides when the stage would stand with ample friction
(``AMPLE_FRICTION``); else it tips when, with ample friction, the forces on it balance but
their torque does not; else it falls (nothing bears its weight and loads).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from furniplan.statics.squeeze import Slip
from furniplan.statics.stage import GRAVITY_M_S2, Load, Stage, StaticModel
from furniplan.statics.system import EquilibriumSystem, equilibrium_system, stands
from furniplan.statics.verdict import Verdict

AMPLE_FRICTION = 100.0  # μ at which nothing slides


def suspects(model: StaticModel, stage: Stage, system: EquilibriumSystem) -> list[str]:
    """The free parts of a stage whose ``system`` has no solution, likeliest to move first
    (by their share of the phase-one slack; by the load on them if that LP fails)."""
    free = system.rows.free
    held = np.array([_held_n(model, stage, n) for n in free])
    res = _least_slack(system, held)
    if res.status != 0:
        return [free[k] for k in np.argsort(-held, kind="stable")]
    r, m = system.A.shape
    slack = (res.x[m : m + r] - res.x[m + r :]).reshape(-1, 2, 3)  # part, force / torque
    share = np.linalg.norm(slack, axis=2).sum(axis=1) / held
    return [free[k] for k in np.argsort(-share, kind="stable")]


def described(model: StaticModel, stage: Stage, system: EquilibriumSystem, name: str) -> Verdict:
    """The verdict that part ``name`` of a stage whose ``system`` has no solution moves."""
    free = system.rows.free
    if name not in system.rows.supported:
        how = "rests on nothing"
    else:
        ample = equilibrium_system(model, stage, AMPLE_FRICTION)
        forces_only = np.delete(
            np.arange(len(ample.rows.b)), 6 * free.index(name) + np.arange(3, 6)
        )
        if stands(ample):
            how = f"slides (friction {system.friction:.2f})"
        else:
            how = "tips" if stands(ample, forces_only) else "falls"
    return Verdict(
        False,
        name,
        f"part {name!r} {how}: no contact forces hold its {model.mass_kg[name]:.2f} kg"
        + _under(stage.loads, name),
    )


def slip_verdict(model: StaticModel, stage: Stage, slip: Slip, friction: float) -> Verdict:
    """The verdict on a stage whose own forces need more friction than ``slip``'s patch
    has: its free part (the lighter, when both are) slides on the other."""
    p = slip.patch
    if p is None:
        name = max(stage.free, key=lambda s: model.mass_kg[s])
        return Verdict(False, name, f"part {name!r} is not shown held: its contact forces "
                                    "were not found")  # fmt: skip
    name = min((s for s in (p.a, p.b) if s in stage.free), key=lambda s: model.mass_kg[s])
    other = "the floor" if p.a is None else repr(p.b if name == p.a else p.a)
    twist = f" and {slip.twist_nm:.2f} N·m" if slip.twist_nm > 1e-3 else ""
    return Verdict(
        False,
        name,
        f"part {name!r} slides on {other}: holding it takes {slip.tangential_n:.1f} N{twist} "
        f"of friction there, where {slip.normal_n:.1f} N presses it (friction {friction:.2f})",
    )


def _least_slack(system: EquilibriumSystem, held_n: NDArray[np.float64]):
    """The phase-one LP: contact forces and a slack both ways on every row, the slack of
    each part's rows weighed by one over ``held_n`` (f,), what holding the part takes."""
    r, m = system.A.shape
    cost = np.concatenate([np.zeros(m), np.tile(np.repeat(1.0 / held_n, 6), 2)])
    identity = np.eye(r)
    A = np.hstack([system.A, identity, -identity])
    return linprog(cost, A_eq=A, b_eq=system.rows.b, bounds=(0, None), method="highs")


def _held_n(model: StaticModel, stage: Stage, name: str) -> float:
    """The weight of part ``name`` and the loads on it, newtons: what holding it takes."""
    pushes = sum(float(np.linalg.norm(ld.force_n)) for ld in stage.loads if ld.part == name)
    return model.mass_kg[name] * GRAVITY_M_S2 + pushes


def _under(loads: tuple[Load, ...], name: str) -> str:
    """What the part bears besides its weight, for the reason."""
    own = [ld for ld in loads if ld.part == name]
    if len(own) == 1:
        x, y, z = np.round(own[0].point_m * 1e3) + 0.0  # no "-0"
        size = float(np.linalg.norm(own[0].force_n))
        return f" under a {size:.1f} N push at ({x:.0f}, {y:.0f}, {z:.0f}) mm"
    if own:
        total = np.linalg.norm(np.sum([ld.force_n for ld in own], axis=0))
        return f" under {len(own)} pushes, {total:.1f} N together"
    others = sorted({ld.part for ld in loads})
    if others:
        return " with the push on " + ", ".join(map(repr, others))
    return ""
