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

from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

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
    """The linear program's rows: ``A`` (6 f, m), the wrench per unit of each of the m cone
    generators, with the ``rows`` it solves and the ``friction`` (μ) of its cones."""

    rows: Rows
    A: NDArray[np.float64]
    friction: float


def equilibrium_rows(model: StaticModel, stage: Stage) -> Rows:
    """The rows of ``stage``'s free parts, and the patches acting on them."""
    free = stage.free
    at = {name: i for i, name in enumerate(free)}
    centroids = np.array([model.centroid_m[n] for n in free]).reshape(-1, 3)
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


UnitLoads = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]
"""A patch's unit loads on its b side: (m, 3) forces (N) at (m, 3) points (m), and (m, 3)
pure torques (N·m) or None."""


def wrench_columns(
    model: StaticModel,
    rows: Rows,
    patches: Sequence[Patch],
    kind: Hashable,
    unit_loads: Callable[[Patch], UnitLoads],
) -> NDArray[np.float64]:
    """(6 f, Σ m) the wrenches on the free parts of every patch's ``unit_loads``, a column
    each, in order: on the patch's b side as given, on its a side opposite (free sides
    only). The wrenches about each side's centroid are derived once per patch and
    ``kind`` of unit loads, and kept on the model."""
    at = {name: i for i, name in enumerate(rows.free)}
    blocks = []
    for patch in patches:
        key = (id(patch), kind)
        if key not in model.derived:
            model.derived[key] = _side_wrenches(model, patch, unit_loads(patch), rows.scale_m)
        sides: dict[str, NDArray[np.float64]] = model.derived[key]  # type: ignore[assignment]
        block = np.zeros((6 * len(rows.free), next(iter(sides.values())).shape[1]))
        for side, wrench in sides.items():
            if side in at:
                block[6 * at[side] : 6 * at[side] + 6] = wrench
        blocks.append(block)
    return np.hstack(blocks) if blocks else np.zeros((6 * len(rows.free), 0))


def _side_wrenches(
    model: StaticModel, patch: Patch, loads: UnitLoads, scale_m: float
) -> dict[str, NDArray[np.float64]]:
    """Part → (6, m) the wrench of the unit loads on it (b as given, a opposite), torques
    about its centroid over ``scale_m``."""
    forces, points, torques = loads
    out = {}
    for side, sign in ((patch.b, 1.0), (patch.a, -1.0)):
        if side is not None:
            moment = cross(points - model.centroid_m[side], forces)
            if torques is not None:
                moment = moment + torques
            out[side] = sign * np.vstack([forces.T, moment.T / scale_m])
    return out


def equilibrium_system(model: StaticModel, stage: Stage, friction: float) -> EquilibriumSystem:
    """The linear program of ``stage`` (see the module docstring) at ``friction`` (μ)."""
    rows = equilibrium_rows(model, stage)
    A = wrench_columns(model, rows, rows.patches, ("cone", friction), lambda p: _cone(p, friction))
    return EquilibriumSystem(rows, A, friction)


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


def _cone(patch: Patch, friction: float) -> UnitLoads:
    """The unit-weight forces of ``patch`` on its ``b`` side and where each acts: every
    cone generator at every corner."""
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
    return np.tile(generators, (k, 1)), np.repeat(patch.points, g, axis=0), None
