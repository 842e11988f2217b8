"""``PairCollision``: the state of a ``CollisionWorld`` and its one test, a moving part
against one obstacle at its final pose.

It builds the coal BVHs of every part once (``Body``), finds the ordered pairs that
collide at their final poses (the model's own overlaps) and answers, for a mover at a
pose, whether any of a pair's checks (``PairModel``) collides: a surface crossing, or one
part entirely inside the other. What counts as a collision is said in
``furniplan.geometry.collision``.
"""

from __future__ import annotations

from collections.abc import Iterable

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.config import Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import (
    as_volume,
    bvh,
    dilated,
    eroded,
    transform3s,
    winding_numbers,
)
from furniplan.geometry.collision_bodies import AABB_SLACK_M, Body, PairModel, inside

_RESOLUTION_M = 5.0e-4
_HULL_FROM_VERTICES = 256


class PairCollision:
    """Coal data of an assembly's parts and the test of one mover against one obstacle.

    The base of ``CollisionWorld`` (which documents the attributes).
    """

    def __init__(self, assembly: Assembly, tolerances: Tolerances = Tolerances()) -> None:  # noqa: B008
        self.assembly = assembly
        self.tolerances = tolerances
        self.checks = 0
        thinnest = min(p.thickness_m for p in assembly.parts)
        self.step_m = tolerances.motion_step_fraction * thinnest
        # Finest subdivision of a path stretch not certified free by clearances (path_free).
        self.resolution_m = min(self.step_m, _RESOLUTION_M)
        self._request = coal.CollisionRequest()
        self._request.security_margin = 0.0
        # Only yes/no is wanted: no contacts, and no refining of near pairs for a distance
        # lower bound (coal's default 1 mm made sliding contacts three times slower).
        self._request.enable_contact = False
        self._request.break_distance = 0.0
        self._result = coal.CollisionResult()
        self._dist_request = coal.DistanceRequest()
        self._dist_result = coal.DistanceResult()
        self._names = assembly.names
        self._index = {n: i for i, n in enumerate(self._names)}
        self._volumes: dict[str, tuple[trimesh.Trimesh, str]] = {}
        self._offsets: dict[tuple[str, float], trimesh.Trimesh] = {}
        self._bodies = {p.name: self._make_body(p.name) for p in assembly.parts}
        self._aabbs = np.array([self._bodies[n].world_aabb for n in self._names])
        # The same bounds as plain floats, for tests of a few boxes at a time.
        self._box_lists = {n: self._bodies[n].world_aabb.tolist() for n in self._names}
        self._boxes: dict[tuple[str, tuple[str, ...]], tuple[list[str], NDArray[np.float64]]] = {}
        self._pairs: dict[tuple[str, str], tuple[PairModel, ...]] = {}
        self._notes: dict[tuple[str, str], str] = {}
        self._overlapping: set[tuple[str, str]] = set()
        self._find_model_overlaps()

    # ----------------------------------------------------------------- construction

    def _volume(self, name: str) -> tuple[trimesh.Trimesh, str]:
        """The part's mesh as a closed volume, part frame, and how it was obtained."""
        if name not in self._volumes:
            self._volumes[name] = as_volume(self.assembly.part(name).mesh)
        return self._volumes[name]

    def _offset(self, name: str, offset_m: float) -> trimesh.Trimesh:
        """The part's volume dilated (``offset_m`` > 0) or eroded (< 0), part frame, cached."""
        key = (name, offset_m)
        if key not in self._offsets:
            vol = self._volume(name)[0]
            self._offsets[key] = dilated(vol, offset_m) if offset_m > 0 else eroded(vol, -offset_m)
        return self._offsets[key]

    def _make_body(self, name: str) -> Body:
        part = self.assembly.part(name)
        mesh = part.mesh
        mover_mesh = eroded(mesh, self.tolerances.collision_m)
        # Only extremes along directions are taken of these (bounds, the floor): a small
        # mesh's own vertices give the same, without the cost of a hull.
        small = len(mesh.vertices) <= _HULL_FROM_VERTICES
        hull = mesh.vertices if small or len(mesh.vertices) <= 3 else mesh.convex_hull.vertices
        hull = np.unique(np.asarray(hull, dtype=np.float64), axis=0)
        T = np.asarray(part.T_world_part, dtype=np.float64)
        world = hull @ T[:3, :3].T + T[:3, 3]
        return Body(
            full=bvh(mesh),
            mover=bvh(mover_mesh),
            mover_triangles=np.asarray(mover_mesh.triangles),
            volume_triangles=np.asarray(self._volume(name)[0].triangles),
            hull_vertices=hull,
            radius_m=float(np.linalg.norm(mesh.vertices, axis=1).max()),
            T_world_part=T,
            tf=transform3s(T),
            world_aabb=np.array([world.min(axis=0), world.max(axis=0)]),
        )

    def _default(self, a: str, b: str) -> PairModel:
        body_a, body_b = self._bodies[a], self._bodies[b]
        return PairModel(
            body_a.mover, body_a.full, body_a.mover_triangles, body_b.full, body_b.volume_triangles
        )

    def _find_model_overlaps(self) -> None:
        """Find the ordered pairs that collide at their final poses and model their overlap."""
        lo, hi = self._aabbs[:, 0], self._aabbs[:, 1]
        near = np.all(lo[:, None, :] <= hi[None, :, :] + AABB_SLACK_M, axis=2)
        near &= np.all(hi[:, None, :] >= lo[None, :, :] - AABB_SLACK_M, axis=2)
        for i, j in zip(*np.nonzero(near), strict=True):
            if i == j:
                continue
            a, b = self._names[i], self._names[j]
            if self._at_final_collides((self._default(a, b),), a, b):
                self._overlapping.add((a, b))

    def _at_final_collides(self, models: tuple[PairModel, ...], a: str, b: str) -> bool:
        body_a = self._bodies[a]
        box = body_a.world_aabb.tolist()
        return self._pair_collides(models, body_a.T_world_part, body_a.tf, box, b)

    def _hits_any(self, part: str, T: NDArray[np.float64], obstacles: Iterable[str]) -> bool:
        """Whether ``part`` at ``T`` (4, 4, float) collides with any of ``obstacles``.

        ``CollisionWorld.penetrates`` with the same checks in the same order (the
        obstacles whose final bounds meet the part's, each pair's models), its bounds
        tests made on plain floats: a removal query asks this at every sample.
        """
        w = self._bodies[part].hull_vertices @ T[:3, :3].T + T[:3, 3]
        lo, hi = w.min(axis=0).tolist(), w.max(axis=0).tolist()
        x0, y0, z0 = lo[0] - AABB_SLACK_M, lo[1] - AABB_SLACK_M, lo[2] - AABB_SLACK_M
        x1, y1, z1 = hi[0] + AABB_SLACK_M, hi[1] + AABB_SLACK_M, hi[2] + AABB_SLACK_M
        tf = None
        for o in dict.fromkeys(obstacles):
            if o == part:
                continue
            found = self._box_lists.get(o)
            if found is None:
                self.assembly.part(o)  # raises, listing the valid names
                continue
            (b0, b1) = found
            if not (
                b0[0] <= x1 and b0[1] <= y1 and b0[2] <= z1
                and b1[0] >= x0 and b1[1] >= y0 and b1[2] >= z0
            ):  # fmt: skip
                continue
            models = self._models(part, o)
            if not models:
                continue
            if tf is None:
                tf = transform3s(T)
            if self._pair_collides(models, T, tf, [lo, hi], o):
                return True
        return False

    def _models(self, part: str, obstacle: str) -> tuple[PairModel, ...]:
        raise NotImplementedError  # ModelOverlaps makes them

    def _pair_collides(
        self,
        models: tuple[PairModel, ...],
        T: NDArray[np.float64],
        tf: coal.Transform3s,
        box: list[list[float]],
        obstacle: str,
    ) -> bool:
        """Whether the mover at pose ``T`` (coal ``tf``, bounds ``box``: its two corners as
        lists of 3 floats) hits ``obstacle``.

        It does when any of ``models`` (the readings of a model overlap) collides.
        """
        body_o = self._bodies[obstacle]
        for model in models:
            self.checks += 1
            self._result.clear()
            if coal.collide(
                model.mover, tf, model.obstacle, body_o.tf, self._request, self._result
            ) or self._contained(model, T, box, self._box_lists[obstacle], body_o):
                return True
        return False

    def _contained(
        self,
        model: PairModel,
        T: NDArray[np.float64],
        box: list[list[float]],
        box_o: list[list[float]],
        body_o: Body,
    ) -> bool:
        """With no surface crossing: is one of the two entirely inside the other?

        ``box`` bounds the mover at ``T``, ``box_o`` the obstacle (corners as lists of 3
        floats); nesting needs nested bounds, so the winding-number test of one vertex runs
        only then.
        """
        T_o = body_o.T_world_part
        if len(model.mover_triangles) == 0 or len(model.obstacle_triangles) == 0:
            return False
        (m0, m1), (o0, o1) = box, box_o
        # Plain floats: this runs at every step of every sweep, and numpy's all() on
        # three numbers costs more than the comparisons.
        mover_in = inside(m0, m1, o0, o1)
        obstacle_in = inside(o0, o1, m0, m1)
        if not (mover_in or obstacle_in):
            return False
        if mover_in:
            p = model.mover_triangles[0, 0] @ T[:3, :3].T + T[:3, 3]
            p_o = (p - T_o[:3, 3]) @ T_o[:3, :3]
            if winding_numbers(p_o[None], model.obstacle_triangles)[0] > 0.5:
                return True
        if obstacle_in:
            q = model.obstacle_triangles[0, 0] @ T_o[:3, :3].T + T_o[:3, 3]
            q_m = (q - T[:3, 3]) @ T[:3, :3]
            return bool(winding_numbers(q_m[None], model.mover_triangles)[0] > 0.5)
        return False
