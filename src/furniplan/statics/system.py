"""The equations of static equilibrium of a stage, as the rows of a linear program.

Each free part has six rows: the net force (N) and the net torque about its volume
centroid divided by the assembly's largest dimension (so every row is in newtons and the
torque rows weigh like the force rows). A contact force acts on a patch's ``b`` side and its
opposite on ``a``; against a fixed part or the floor only the free side has rows.

In the linear program the unknowns are one non-negative weight per generator of a patch
corner's friction cone, linearised as a pyramid of ``PYRAMID_EDGES`` edges on the cone
(inscribed in it, so never more friction than Coulomb's). A bilateral patch (an overlap
joint) has its normal both ways and no friction; a frictionless patch its normal alone.
``A @ x = b``: ``b`` is minus gravity and the loads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.sparse import csc_array

from furniplan.statics.patch import Patch
from furniplan.statics.polygons import cross
from furniplan.statics.stage import GRAVITY_M_S2, Stage, StaticModel

PYRAMID_EDGES = 8


@dataclass(frozen=True, eq=False)
class Rows:
    """The equilibrium rows of a stage, before any unknowns.

    free: the free parts, in row order (rows 6i..6i+5 are part i's: force x, y, z, then
        torque x, y, z over ``scale_m``).
    b: (6 f,) float, newtons: minus the gravity and loads on each free part.
    patches: the patches that act on a free part, among the parts present.
    centroids: (f, 3) float, metres: the free parts' volume centroids.
    scale_m: the length torque rows are divided by, metres.
    """

    free: tuple[str, ...]
    b: NDArray[np.float64]
    patches: tuple[Patch, ...]
    centroids: NDArray[np.float64]
    scale_m: float

    @property
    def supported(self) -> frozenset[str]:
        """The free parts some patch touches."""
        return frozenset(s for p in self.patches for s in (p.a, p.b) if s in self.free)


@dataclass(frozen=True, eq=False)
class EquilibriumSystem:
    """The linear program's rows: ``A`` (6 f, m) sparse, the wrench per unit of each of the
    m cone generators, with the ``rows`` it solves and the ``friction`` (μ) of its cones."""

    rows: Rows
    A: csc_array
    friction: float


def equilibrium_rows(model: StaticModel, stage: Stage) -> Rows:
    """The rows of ``stage``'s free parts, and the patches acting on them."""
    free = stage.free
    at = {name: i for i, name in enumerate(free)}
    centroids = np.array([model.assembly.part(n).centroid for n in free]).reshape(-1, 3)
    scale = max(model.assembly.largest_dimension_m, 1e-6)
    patches = tuple(p for p in model.patches_among(stage.present) if p.b in at or p.a in at)
    b = np.zeros((len(free), 6))
    for i, name in enumerate(free):
        b[i, 2] = model.mass_kg[name] * GRAVITY_M_S2
    for load in stage.loads:
        if load.part in at:
            i = at[load.part]
            arm = load.point_m - centroids[i]
            b[i] -= np.concatenate([load.force_n, cross(arm, load.force_n) / scale])
    return Rows(free, b.ravel(), patches, centroids, scale)


UnitLoads = tuple[Patch, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]
"""Unit loads of a patch on its b side: the patch, (m, 3) forces (N) at (m, 3) points (m),
and (m, 3) pure torques (N·m) or None."""


def wrench_columns(rows: Rows, unit_loads: list[UnitLoads]) -> csc_array:
    """(6 f, Σ m) the wrenches on the free parts of every unit load, a column each, in
    order: on the patch's b side as given, on its a side opposite (free sides only)."""
    r, c, v = [np.zeros(0, int)], [np.zeros(0, int)], [np.zeros(0)]
    start = 0
    for patch, forces, points, torques in unit_loads:
        m = len(forces)
        for side, sign in ((patch.b, 1.0), (patch.a, -1.0)):
            if side not in rows.free:
                continue
            i = rows.free.index(side)
            moment = cross(points - rows.centroids[i], forces)
            if torques is not None:
                moment = moment + torques
            v.append(sign * np.vstack([forces.T, moment.T / rows.scale_m]).ravel())
            r.append(np.repeat(6 * i + np.arange(6), m))
            c.append(np.tile(start + np.arange(m), 6))
        start += m
    shape = (6 * len(rows.free), start)
    return csc_array((np.concatenate(v), (np.concatenate(r), np.concatenate(c))), shape=shape)


def equilibrium_system(model: StaticModel, stage: Stage, friction: float) -> EquilibriumSystem:
    """The linear program of ``stage`` (see the module docstring) at ``friction`` (μ)."""
    rows = equilibrium_rows(model, stage)
    cones: list[UnitLoads] = [(p, *_cone(p, friction), None) for p in rows.patches]
    return EquilibriumSystem(rows, wrench_columns(rows, cones), friction)


def stands(system: EquilibriumSystem, rows: NDArray[np.intp] | None = None) -> bool:
    """Whether some contact forces solve ``system`` (its ``rows`` alone, when given).

    HiGHS looks for the least total force: any solution will do, the least keeps it bounded.
    """
    b = system.rows.b
    A, b = (system.A, b) if rows is None else (system.A[rows], b[rows])
    if A.shape[1] == 0:  # no contact at all: only an unloaded part stays
        return not np.any(b)
    cost = np.ones(A.shape[1])
    return bool(linprog(cost, A_eq=A, b_eq=b, bounds=(0, None), method="highs").status == 0)


def _cone(patch: Patch, friction: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(m, 3) the unit-weight forces of ``patch`` on its ``b`` side and (m, 3) where each
    acts: every cone generator at every corner."""
    n = patch.normal
    if patch.bilateral:
        generators = np.stack([n, -n])
    elif patch.frictional and friction > 0.0:
        u, v = patch.tangents
        angles = 2.0 * np.pi * np.arange(PYRAMID_EDGES) / PYRAMID_EDGES
        generators = n + friction * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
    else:
        generators = n[None, :]
    k, g = len(patch.points), len(generators)
    return np.tile(generators, (k, 1)), np.repeat(patch.points, g, axis=0)
