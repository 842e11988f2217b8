"""Collisions found on an approximate part shape, confirmed on the part's real mesh.

MuJoCo collides a part by convex pieces; where they are hulls (an open mesh, a
region the cuts leave non-convex, CoACD's pieces), a contact may be with space
the part does not fill: the middle of a ring, the hollow under a seat. Such a
collision is replayed again over its samples with the part's real mesh (coal,
and winding numbers for a shape inside a closed part) against the very shapes
MuJoCo posed: the arms' and tools' are the planner's own (``arm_body.py``). A
collision deeper there than the tolerance is reported with the real depth; one
that is not becomes a note with the depth it had on the approximation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import bvh, transform3s, winding_numbers
from furniplan.geometry.part import Part
from furniplan.sim.cell import Cell
from furniplan.sim.mjcf import Entity, Scene
from furniplan.sim.report import Collision

_CONTACTS = 64  # contacts coal reports per pair: the deepest is among them


@dataclass(frozen=True)
class Confirmation:
    """collisions: the ones that stand (approximate ones with their real depth);
    notes: one per collision the real meshes do not confirm."""

    collisions: tuple[Collision, ...]
    notes: tuple[str, ...]


class RealShapes:
    """The parts' real meshes as coal BVHs, made when first asked."""

    def __init__(self, parts: Mapping[str, Part]) -> None:
        self.parts = parts
        self._bvh: dict[str, coal.BVHModelOBBRSS] = {}

    def model(self, name: str) -> coal.BVHModelOBBRSS:
        if name not in self._bvh:
            self._bvh[name] = bvh(self.parts[name].mesh)
        return self._bvh[name]


def confirm(
    collisions: tuple[Collision, ...],
    approximate: set[str],
    cell: Cell,
    times: NDArray[np.float64],
    allowed: Mapping[tuple[str, str], float],
    tolerance_m: float,
) -> Confirmation:
    """Keep the collisions of exact shapes; replay those of an ``approximate`` part's
    pieces on its real mesh over the samples ``times`` of their spell."""
    real = RealShapes({p.name: p for p in cell.parts})
    kept: list[Collision] = []
    notes: list[str] = []
    for c in collisions:
        parts = [name for name in approximate if f"part {name!r}" in (c.body_a, c.body_b)]
        if not parts:
            kept.append(c)
            continue
        spell = times[(times >= c.start_s - 1e-9) & (times <= c.end_s + 1e-9)]
        depth, at = _deepest(cell, real, c, spell)
        if depth > allowed.get((c.body_a, c.body_b), 0.0) + tolerance_m:
            kept.append(replace(c, depth_m=depth, time_s=at))
            continue
        notes.append(
            f"{c.body_a} x {c.body_b}: {c.depth_m * 1e3:.1f} mm deep on the approximate "
            f"shape of {', '.join(repr(n) for n in sorted(parts))} at t={c.time_s:.2f} s, "
            f"{depth * 1e3:.1f} mm on its real mesh: not a collision"
        )
    return Confirmation(tuple(kept), tuple(notes))


def _deepest(
    cell: Cell, real: RealShapes, c: Collision, spell: NDArray[np.float64]
) -> tuple[float, float]:
    """The deepest the two bodies of ``c`` meet on real shapes over the instants
    ``spell``, and when (0 and the spell's start when they never meet)."""
    scene = cell.scene
    a, b = (_entity(scene, label) for label in (c.body_a, c.body_b))
    best, at = 0.0, float(spell[0]) if len(spell) else c.start_s
    for t in spell.tolist():
        cell.set_time(t)
        d = _depth(scene, real, a, b, c.depth_m)
        if d > best:
            best, at = d, t
    return best, at


def _entity(scene: Scene, label: str) -> Entity:
    return next(e for e in scene.geom_entity if e.label == label)


def _depth(scene: Scene, real: RealShapes, a: Entity, b: Entity, approx_m: float) -> float:
    """How deep ``a`` and ``b`` meet as posed now, on real shapes (metres, 0 apart)."""
    if a.kind == "part" and b.kind == "part":
        return _part_part(scene, real, a, b, approx_m)
    if b.kind == "part":
        a, b = b, a
    assert a.part is not None
    part = real.parts[a.part]
    T = scene.part_pose(a.part)
    if b.kind == "floor":
        lowest = float((part.mesh.vertices @ T[:3, :3].T)[:, 2].min() + T[2, 3])
        return max(0.0, -lowest)
    model, tf = real.model(a.part), transform3s(T)
    deepest = 0.0
    for g, entity in enumerate(scene.geom_entity):
        shape = scene.geom_shape[g]
        if entity != b or shape is None:
            continue
        T_geom = _geom_pose(scene, g)
        deepest = max(deepest, _shape_depth(model, tf, shape.geometry(), T_geom))
        if part.watertight and _inside(part, T, T_geom[:3, 3]):
            deepest = max(deepest, approx_m)  # the whole shape within the part's solid
    return deepest


def _part_part(scene: Scene, real: RealShapes, a: Entity, b: Entity, approx_m: float) -> float:
    """Two parts meet on their real meshes when their surfaces cross or one holds a
    corner of the other; their depth is then the pieces' (coal measures none for
    two meshes)."""
    assert a.part is not None and b.part is not None
    Ta, Tb = scene.part_pose(a.part), scene.part_pose(b.part)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    crossed = coal.collide(real.model(a.part), transform3s(Ta), real.model(b.part),
                           transform3s(Tb), req, res)  # fmt: skip
    if crossed:
        return approx_m
    for x, y, Tx, Ty in ((a, b, Ta, Tb), (b, a, Tb, Ta)):
        assert x.part is not None and y.part is not None
        inner = real.parts[x.part]
        outer = real.parts[y.part]
        corner = (inner.mesh.vertices[:1] @ Tx[:3, :3].T) + Tx[:3, 3]
        if outer.watertight and _inside(outer, Ty, corner[0]):
            return approx_m
    return 0.0


def _geom_pose(scene: Scene, g: int) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = scene.data.geom_xmat[g].reshape(3, 3)
    T[:3, 3] = scene.data.geom_xpos[g]
    return T


def _shape_depth(
    model: coal.BVHModelOBBRSS,
    tf: coal.Transform3s,
    geometry: coal.CollisionGeometry,
    T_geom: NDArray[np.float64],
) -> float:
    req = coal.CollisionRequest()
    req.enable_contact = True
    req.num_max_contacts = _CONTACTS
    res = coal.CollisionResult()
    if not coal.collide(model, tf, geometry, transform3s(T_geom), req, res):
        return 0.0
    return max(0.0, *(-float(k.penetration_depth) for k in res.getContacts()))


def _inside(part: Part, T_world_part: NDArray[np.float64], point: NDArray[np.float64]) -> bool:
    """Whether a world point lies within the closed part's solid (winding number)."""
    local = (np.asarray(point, dtype=float) - T_world_part[:3, 3]) @ T_world_part[:3, :3]
    return bool(winding_numbers(local[None], np.asarray(part.mesh.triangles))[0] > 0.5)
