"""Friction without a squeeze: the contact forces the loads themselves make.

The linear program (``statics.system``) asks whether *some* contact forces hold the parts.
Rigid parts admit forces that press them together from nowhere: a shelf between two free
sides "held" by friction from squeezing the sides against it, which nothing does. Parts
set down without force press only where the loads push them, as elastic contacts placed
stress-free do. This check keeps only those forces, the least-energy ones of contacts that
give sideways far more readily than they give in (``PRESSING_COMPLIANCE``):

1. friction only where pressing cannot hold: the least tangential forces (squared, a
   patch's weighed by one over its area: a larger patch is stiffer and takes more);
2. with that friction, the least normal forces (squared, likewise weighed). A squeeze
   costs and holds nothing, so none is added;
3. each frictional patch within Coulomb's cone: ``|T| / (μ N) + |M| / (μ N r) <= 1``, with
   T the tangential force at its centroid, M the twist about its normal, N the normal
   force and r half its corners' mean distance from the centroid (conservative: the
   mean lever arm of friction over a convex region is larger).

Steps 1 and 2 are one quadratic program (``statics.qp``). Where step 3 fails, the stage
slips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.statics.patch import Patch
from furniplan.statics.qp import least_squares_forces
from furniplan.statics.stage import Stage, StaticModel
from furniplan.statics.system import Rows, UnitLoads, equilibrium_rows, wrench_columns

# How much less a contact gives in than it gives sideways: friction only where pressing
# cannot hold.
PRESSING_COMPLIANCE = 1.0e-6
_MIN_AREA_M2 = 1.0e-6  # a line or a point contact counts as this stiff
_MIN_LEVER_M = 1.0e-4  # a patch narrower than this resists no twist
_SLACK = 1.0e-6  # friction used beyond 1 by this much is rounding


@dataclass(frozen=True, eq=False)
class Slip:
    """The patch that slips worst: ``use`` (> 1) of its friction, where ``tangential_n``
    of friction and ``twist_nm`` against turning are needed and ``normal_n`` presses.
    ``patch`` None: the forces were not found (the program did not converge), so the stage
    is not shown to stay."""

    patch: Patch | None
    use: float
    tangential_n: float
    twist_nm: float
    normal_n: float


def worst_slip(model: StaticModel, stage: Stage, friction: float) -> Slip | None:
    """The patch whose friction the stage's own forces exceed most; None when none does.

    The stage must have some equilibrium (``statics.system.stands``).
    """
    rows = equilibrium_rows(model, stage)
    if not rows.patches:
        return None
    normal, bilateral, n_cost = _normal_columns(model, rows)
    slipping = [p for p in rows.patches if p.frictional and not p.bilateral and friction > 0]
    corner_of = np.repeat(np.arange(len(rows.patches)), [len(p.points) for p in rows.patches])
    index = {id(p): k for k, p in enumerate(rows.patches)}
    tiny = _SLACK * max(float(np.abs(rows.b).max()), 1e-12)  # newtons: rounding
    # 1. friction shared as the patches' areas (their stiffness).
    share = np.array([max(p.area_m2, _MIN_AREA_M2) for p in slipping])
    first = _forces(model, rows, (normal, n_cost, bilateral), slipping, share)
    if first is None:
        return Slip(None, np.inf, 0.0, 0.0, 0.0)
    pressed = np.bincount(corner_of, weights=first.normal, minlength=len(rows.patches))
    on = np.array([pressed[index[id(p)]] for p in slipping]).reshape(-1)
    # 2. no friction where nothing presses (Coulomb); elsewhere shared as the pressing,
    # so that patches that must share one load use the same part of their friction.
    kept = [p for p, n in zip(slipping, on, strict=True) if n > tiny]
    second = _forces(model, rows, (normal, n_cost, bilateral), kept, on[on > tiny])
    if second is None:  # friction is needed where nothing presses: the largest such need
        unpressed = [k for k, n in enumerate(on) if n <= tiny]
        k = max(unpressed, key=lambda k: first.need[k])
        return Slip(slipping[k], np.inf, first.tangential[k], first.twist[k], 0.0)
    pressed = np.bincount(corner_of, weights=second.normal, minlength=len(rows.patches))
    worst: Slip | None = None
    for k, patch in enumerate(kept):
        normal_n = max(float(pressed[index[id(patch)]]), 0.0)
        if second.need[k] <= tiny:
            continue
        use = second.need[k] / (friction * normal_n) if normal_n > tiny else np.inf
        if use > 1.0 + _SLACK and (worst is None or use > worst.use):
            worst = Slip(patch, float(use), second.tangential[k], second.twist[k], normal_n)
    return worst


@dataclass(frozen=True, eq=False)
class _Forces:
    """One solution: normal (c,) per corner, and per frictional patch its tangential force
    (p,), twist (p,) N·m and friction needed (p,) N (tangential plus twist over lever)."""

    normal: NDArray[np.float64]
    tangential: NDArray[np.float64]
    twist: NDArray[np.float64]
    need: NDArray[np.float64]


def _forces(
    model: StaticModel,
    rows: Rows,
    normals: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]],
    patches: list[Patch],
    share: NDArray[np.float64],
) -> _Forces | None:
    """The least-energy forces with friction on ``patches`` only, each as stiff sideways
    as its (p,) ``share`` (relative); None when they cannot hold the stage. ``normals``:
    the normal columns, their costs and which act both ways (``_normal_columns``)."""
    normal, n_cost, bilateral = normals
    tangent, t_cost, levers = _tangent_columns(model, rows, patches, share)
    scale = 1.0 / max(float(np.abs(rows.b).max()), 1e-12)
    x = least_squares_forces(
        np.hstack([normal, tangent]),
        rows.b * scale,
        np.concatenate([PRESSING_COMPLIANCE * n_cost**2, t_cost**2]),
        np.concatenate([~bilateral, np.zeros(tangent.shape[1], bool)]),
    )
    if x is None:
        return None
    t = x[normal.shape[1] :] / scale
    widths = np.where(levers > 0.0, 3, 2)
    starts = np.cumsum(widths) - widths
    tangential = np.array([np.linalg.norm(t[s : s + 2]) for s in starts])
    twist = np.array([abs(t[s + 2]) * rows.scale_m if w == 3 else 0.0
                      for s, w in zip(starts, widths, strict=True)])  # fmt: skip
    lever = np.where(levers > 0.0, levers, 1.0)
    return _Forces(x[: normal.shape[1]] / scale, tangential, twist, tangential + twist / lever)


def _normal_columns(
    model: StaticModel, rows: Rows
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
    """The normal force at every corner of every patch: columns (6 f, c), whether each
    acts both ways (c,) (a joint's) and their costs (c,) (the corner's stiffness share, its
    patch's area over its corners, to the power −1/2, relative to the mean)."""
    bilateral, share = [], []
    for p in rows.patches:
        k = len(p.points)
        bilateral.append(np.full(k, p.bilateral))
        share.append(np.full(k, max(p.area_m2, _MIN_AREA_M2) / k))
    s = np.concatenate(share)
    A = wrench_columns(model, rows, rows.patches, "normal", _normal_loads)
    return A, np.concatenate(bilateral), np.sqrt(s.mean() / s)


def _normal_loads(p: Patch) -> UnitLoads:
    return np.tile(p.normal, (len(p.points), 1)), p.points, None


def _tangent_columns(
    model: StaticModel, rows: Rows, patches: list[Patch], share: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per patch, friction along its two tangents at its centroid, and a twist about its
    normal where it is wide enough to resist one: columns (6 f, t), their costs (t,) (one
    over the square root of the patch's (p,) ``share`` of stiffness relative to the mean,
    the twist's also over the patch's lever) and the levers (p,), metres (0: no twist)."""
    costs, levers = [], []
    mean = float(np.mean(share)) if len(share) else 1.0
    for p, stiffness in zip(patches, share, strict=True):
        lever = _lever(p)
        weight = float(np.sqrt(mean / stiffness))
        costs += [weight, weight] + ([weight * rows.scale_m / lever] if lever > 0.0 else [])
        levers.append(lever)
    A = wrench_columns(model, rows, patches, "tangent", lambda p: _tangent_loads(p, rows.scale_m))
    return A, np.array(costs), np.array(levers)


def _lever(p: Patch) -> float:
    """Half the mean distance of the patch's corners from its centroid, metres; 0 for a
    patch too narrow to resist a twist."""
    lever = 0.5 * float(np.linalg.norm(p.points - p.centroid, axis=1).mean())
    return lever if lever > _MIN_LEVER_M else 0.0


def _tangent_loads(p: Patch, scale_m: float) -> UnitLoads:
    """Friction along the two tangents at the centroid, and a twist about the normal (its
    unknown in newtons: its torque over ``scale_m``) where the patch resists one."""
    u, v = p.tangents
    forces, torques = [u, v], [np.zeros(3), np.zeros(3)]
    if _lever(p) > 0.0:
        forces.append(np.zeros(3))
        torques.append(p.normal * scale_m)
    return np.array(forces), np.tile(p.centroid, (len(forces), 1)), np.array(torques)
