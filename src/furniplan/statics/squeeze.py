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
from scipy.sparse import csc_array, hstack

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
    scale = 1.0 / max(float(np.abs(rows.b).max()), 1e-12)
    normal, bilateral, n_cost = _normal_columns(rows)
    slipping = [p for p in rows.patches if p.frictional and not p.bilateral and friction > 0]
    tangent, t_cost, levers = _tangent_columns(rows, slipping)
    x = least_squares_forces(
        hstack([normal, tangent], format="csc").toarray(),
        rows.b * scale,
        np.concatenate([PRESSING_COMPLIANCE * n_cost**2, t_cost**2]),
        np.concatenate([~bilateral, np.zeros(tangent.shape[1], bool)]),
    )
    if x is None:
        return Slip(None, np.inf, 0.0, 0.0, 0.0)
    n, t = x[: normal.shape[1]] / scale, x[normal.shape[1] :] / scale
    corners = np.repeat(np.arange(len(rows.patches)), [len(p.points) for p in rows.patches])
    pressed = np.bincount(corners, weights=n, minlength=len(rows.patches))
    index = {id(p): k for k, p in enumerate(rows.patches)}
    tiny = _SLACK / scale  # newtons: rounding, against the largest load
    worst: Slip | None = None
    start = 0
    for patch, lever in zip(slipping, levers, strict=True):
        width = 3 if lever > 0.0 else 2
        tk = t[start : start + width]
        start += width
        tangential = float(np.linalg.norm(tk[:2]))
        twist = abs(float(tk[2])) * rows.scale_m if width == 3 else 0.0
        need = tangential + (twist / lever if width == 3 else 0.0)
        normal_n = max(float(pressed[index[id(patch)]]), 0.0)
        if need <= tiny:
            continue
        use = need / (friction * normal_n) if normal_n > tiny else np.inf
        if use > 1.0 + _SLACK and (worst is None or use > worst.use):
            worst = Slip(patch, float(use), tangential, twist, normal_n)
    return worst


def _normal_columns(rows: Rows) -> tuple[csc_array, NDArray[np.bool_], NDArray[np.float64]]:
    """The normal force at every corner of every patch: columns (6 f, c), whether each
    acts both ways (c,) (a joint's) and their costs (c,) (the corner's stiffness share, its
    patch's area over its corners, to the power −1/2, relative to the mean)."""
    loads: list[UnitLoads] = []
    bilateral, share = [], []
    for p in rows.patches:
        k = len(p.points)
        loads.append((p, np.tile(p.normal, (k, 1)), p.points, None))
        bilateral.append(np.full(k, p.bilateral))
        share.append(np.full(k, max(p.area_m2, _MIN_AREA_M2) / k))
    s = np.concatenate(share)
    return wrench_columns(rows, loads), np.concatenate(bilateral), np.sqrt(s.mean() / s)


def _tangent_columns(
    rows: Rows, patches: list[Patch]
) -> tuple[csc_array, NDArray[np.float64], NDArray[np.float64]]:
    """Per patch, friction along its two tangents at its centroid, and a twist about its
    normal where it is wide enough to resist one: columns (6 f, t), their costs (t,) (the
    tangents' as the normals', the twist's also over the patch's lever) and the levers
    (p,), metres (0: no twist column)."""
    loads: list[UnitLoads] = []
    costs, levers = [], []
    mean_area = np.mean([max(p.area_m2, _MIN_AREA_M2) for p in rows.patches])
    for p in patches:
        u, v = p.tangents
        lever = 0.5 * float(np.linalg.norm(p.points - p.centroid, axis=1).mean())
        lever = lever if lever > _MIN_LEVER_M else 0.0
        weight = float(np.sqrt(mean_area / max(p.area_m2, _MIN_AREA_M2)))
        forces, torques = [u, v], [np.zeros(3), np.zeros(3)]
        costs += [weight, weight]
        if lever > 0.0:  # the twist's unknown is in newtons: its torque over scale_m
            forces.append(np.zeros(3))
            torques.append(p.normal * rows.scale_m)
            costs.append(weight * rows.scale_m / lever)
        points = np.tile(p.centroid, (len(forces), 1))
        loads.append((p, np.array(forces), points, np.array(torques)))
        levers.append(lever)
    return wrench_columns(rows, loads), np.array(costs), np.array(levers)
