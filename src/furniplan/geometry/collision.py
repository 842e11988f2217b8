r"""``CollisionWorld``: does a part at some pose penetrate the parts around it?

The one stateful object of the geometry layer: it builds coal BVHs once per part and answers
pose, path and sweep queries for one moving part against obstacles at their final poses.

What counts as a collision
--------------------------
A moving part collides with an obstacle when it sinks into it by more than
``Tolerances.collision_m`` beyond the overlap the pair already has in the model. Touching is
never a collision. coal's mesh–mesh penetration depths are not usable for this (for touching
or coplanar triangles they are arbitrary), and a negative security margin cannot grant an
allowed depth, so instead:

* the moving part is tested *eroded*: its surface offset inwards by ``collision_m``
  (``coal_mesh.eroded``), with security margin 0. A part touching an obstacle is then
  ``collision_m`` away from it, and one sunk deeper than ``collision_m`` crosses its surface,
  which coal's boolean test detects reliably.
* a pair (a, b) that already interpenetrates in the model (dowels, tenons, modelling error)
  overlaps in a region O = a0 ∩ b0 the model does not say the owner of: a tenon owns it and
  its neighbour has a hole, or the neighbour owns it and the tenon is shorter. Moving a is a
  collision when it is one under *either* reading: a hits ``b \ a0`` (b carved by a's
  final-pose solid: a owns O), or ``a \ b0`` hits b (b owns O). Both carvings are
  manifold3d booleans, computed once per pair. So a tenon slides out of its hole, the part
  with the hole slides off the tenon, and neither moves sideways into the other or deepens
  the overlap. (Carving only b, as in ``b \ a0`` alone, would let the holed part slide
  sideways through the tenon.)
  Fallbacks, when a carving is impossible or does not clear the final pose (meshes that are
  not volumes; see ``pair_notes``): each mesh is first replaced by a repaired mesh or, failing
  that, its convex hull (a hull of a0 carves more of b, so a may then move anywhere inside
  ``hull(a0)`` within b); one reading that works is used alone; failing both, a is eroded for
  this pair by the smallest depth that clears its final pose, i.e. a may sink into b by that
  depth everywhere; failing that, b is no obstacle to a.
* a part entirely inside another crosses no surface; a winding-number test of one vertex
  catches that.
"""

from __future__ import annotations

from collections.abc import Iterable

import coal
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from furniplan.geometry.coal_mesh import transform3s
from furniplan.geometry.collision_bodies import AABB_SLACK_M, PairModel
from furniplan.geometry.model_overlaps import ModelOverlaps

_BOXES_KEPT = 4096  # obstacle lists whose bounds are kept (``_obstacle_boxes``)


class CollisionWorld(ModelOverlaps):
    """Collision queries for one moving part against obstacles at their final poses.

    Poses are absolute ``T_world_part`` (4, 4) of the moving part; its final pose is
    ``assembly.part(name).T_world_part``. ``checks`` counts the pairwise coal queries made.
    The carvings of pairs that overlap in the model are made on first use of the pair.
    ``pair_notes`` (which makes them all) lists, per such ordered pair (mover, obstacle), how
    the overlap is honoured: "carved" (both readings, see the module docstring), "carved
    (mover owns overlap)" or "carved (obstacle owns overlap)" (one reading only), a suffix
    "(repaired mesh)" or "(convex hull)" when a mesh had to be replaced, "eroded by X mm",
    or "ignored".
    """

    def _world_aabb(self, part: str, T: NDArray[np.float64]) -> NDArray[np.float64]:
        """(2, 3) exact world bounds of the part at pose ``T``."""
        w = self._bodies[part].hull_vertices @ T[:3, :3].T + T[:3, 3]
        return np.array([w.min(axis=0), w.max(axis=0)])

    def _candidates(
        self, part: str, obstacles: Iterable[str], aabb: NDArray[np.float64]
    ) -> list[str]:
        """The obstacles (excluding ``part``) whose final-pose bounds meet ``aabb`` (2, 3)."""
        names, box = self._obstacle_boxes(part, tuple(obstacles))
        if not names:
            return []
        hit = (box[:, 0] <= aabb[1] + AABB_SLACK_M).all(axis=1)
        hit &= (box[:, 1] >= aabb[0] - AABB_SLACK_M).all(axis=1)
        return [n for n, h in zip(names, hit.tolist(), strict=True) if h]

    def _obstacle_boxes(
        self, part: str, obstacles: tuple[str, ...]
    ) -> tuple[list[str], NDArray[np.float64]]:
        """The distinct ``obstacles`` but ``part``, and their final-pose bounds (n, 2, 3);
        kept per list, since a validity test asks about the same few at every check."""
        key = (part, obstacles)
        found = self._boxes.get(key)
        if found is None:
            names = list(dict.fromkeys(o for o in obstacles if o != part))
            for n in names:
                if n not in self._index:
                    self.assembly.part(n)  # raises, listing the valid names
            box = self._aabbs[np.array([self._index[n] for n in names], dtype=int)]
            if len(self._boxes) >= _BOXES_KEPT:  # a long search meets many lists: bounded
                self._boxes.clear()
            found = self._boxes[key] = (names, box)
        return found

    def _first_hit(
        self,
        part: str,
        T: NDArray[np.float64],
        candidates: list[str],
        all_hits: bool = False,
        aabb: NDArray[np.float64] | None = None,
    ) -> list[str]:
        """The candidates the part at ``T`` collides with (only the first unless ``all_hits``);
        ``aabb``: the part's bounds at ``T`` when the caller has them."""
        if not candidates:
            return []
        tf = transform3s(T)
        box = (self._world_aabb(part, T) if aabb is None else aabb).tolist()
        hits = []
        for o in candidates:
            models = self._models(part, o)
            if models and self._pair_collides(models, T, tf, box, o):
                hits.append(o)
                if not all_hits:
                    break
        return hits

    # ----------------------------------------------------------------- public queries

    def penetrates(
        self, part: str, T_world_part: NDArray[np.float64], obstacles: Iterable[str]
    ) -> bool:
        """Whether ``part`` at ``T_world_part`` (4, 4) collides with any of ``obstacles``."""
        return self._hits_any(part, np.asarray(T_world_part, dtype=np.float64), obstacles)

    def colliding_with(
        self, part: str, T_world_part: NDArray[np.float64], obstacles: Iterable[str]
    ) -> tuple[str, ...]:
        """The obstacles ``part`` at ``T_world_part`` (4, 4) collides with, in the given order."""
        T = np.asarray(T_world_part, dtype=np.float64)
        aabb = self._world_aabb(part, T)
        cands = self._candidates(part, obstacles, aabb)
        return tuple(self._first_hit(part, T, cands, all_hits=True, aabb=aabb))

    def below_floor(self, part: str, T_world_part: NDArray[np.float64]) -> bool:
        """Whether the part's lowest point is below ``z = -collision_m``."""
        T = np.asarray(T_world_part, dtype=np.float64)
        z = self._bodies[part].hull_vertices @ T[2, :3] + T[2, 3]
        return bool(z.min() < -self.tolerances.collision_m)

    def distance(
        self, part: str, T_world_part: NDArray[np.float64], obstacles: Iterable[str]
    ) -> float:
        """Smallest distance, metres, from the part to the obstacles; 0 when it penetrates.

        Measured from the part's surface to each obstacle as the mover sees it (carved where
        the pair overlaps in the model); ``inf`` when there are no obstacles.
        """
        T = np.asarray(T_world_part, dtype=np.float64)
        names = [o for o in dict.fromkeys(obstacles) if o != part]
        if self._first_hit(part, T, self._candidates(part, names, self._world_aabb(part, T))):
            return 0.0
        return self._min_distance(part, transform3s(T), names, np.inf, shrunk=False)

    def path_free(
        self,
        part: str,
        poses: NDArray[np.float64],
        obstacles: Iterable[str],
        floor: bool = True,
    ) -> int | None:
        """Check a path of poses (k, 4, 4), joined by linear translation and slerp rotation.

        Returns None when the whole path is free, else the index of the first colliding
        segment (0 also when the first pose collides). With ``floor``, sinking below the
        floor counts as a collision.

        Each segment is first checked at poses no more than ``step_m`` apart (motion bounded
        by |dt| + |dθ|·radius), so nothing thinner than twice ``step_m`` can be tunnelled
        through. The stretches between checked poses are then certified: a pose whose eroded
        part is at distance c from everything cannot collide within a displacement c, so a
        stretch whose two ends' clearances add up to its length is free; others are halved
        and checked again, down to ``resolution_m``. So between checks a part may graze an
        obstacle by at most ``collision_m + resolution_m / 2``, not by up to ``step_m / 2``.
        """
        P = np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4)
        names = list(dict.fromkeys(o for o in obstacles if o != part))
        if len(P) == 0:
            return None
        body = self._bodies[part]
        if self._pose_blocked(part, P[0], names, floor):
            return 0
        for i in range(len(P) - 1):
            T0, T1 = P[i], P[i + 1]
            dt = T1[:3, 3] - T0[:3, 3]
            rotvec = Rotation.from_matrix(T0[:3, :3].T @ T1[:3, :3]).as_rotvec()
            move = float(np.linalg.norm(dt) + np.linalg.norm(rotvec) * body.radius_m)
            # Obstacles met anywhere along the segment: bounds of both ends, grown by rotation.
            ends = np.concatenate([self._world_aabb(part, T0), self._world_aabb(part, T1)])
            grow = np.linalg.norm(rotvec) * body.radius_m
            swept = np.array([ends.min(axis=0) - grow, ends.max(axis=0) + grow])
            cands = self._candidates(part, names, swept)
            if not np.any(rotvec):
                box0 = self._world_aabb(part, T0)
                cands = [o for o in cands if not self._stays_apart(box0, dt, o)]
            if not self._segment_free(part, T0, (dt, rotvec, move), cands, floor):
                return i
        return None

    def _stays_apart(
        self, box: NDArray[np.float64], dt: NDArray[np.float64], obstacle: str
    ) -> bool:
        """Whether translating a part with bounds ``box`` (2, 3) by ``dt`` (3,) keeps it clear
        of ``obstacle``: their bounds at most touch across an axis ``dt`` does not move
        towards. Exact: the eroded mover then never reaches the obstacle (or any carving of
        it), so a part sliding along or leaving its contact needs no clearance queries."""
        other = self._bodies[obstacle].world_aabb
        for k in range(3):
            if other[0, k] - box[1, k] >= -AABB_SLACK_M and dt[k] <= 0.0:
                return True
            if box[0, k] - other[1, k] >= -AABB_SLACK_M and dt[k] >= 0.0:
                return True
        return False

    def _segment_free(
        self,
        part: str,
        T0: NDArray[np.float64],
        motion: tuple[NDArray[np.float64], NDArray[np.float64], float],
        cands: list[str],
        floor: bool,
    ) -> bool:
        """Whether the motion T0 → (T0 moved by ``dt``, turned by ``rotvec``) is free,
        ``motion`` being (dt, rotvec, how far its farthest point moves)."""
        dt, rotvec, move = motion

        def pose(s: float) -> NDArray[np.float64]:
            T = np.eye(4)
            T[:3, :3] = T0[:3, :3] @ Rotation.from_rotvec(s * rotvec).as_matrix()
            T[:3, 3] = T0[:3, 3] + s * dt
            return T

        n = max(1, int(np.ceil(move / self.step_m)))
        grid = np.arange(n + 1) / n
        clearance = [self._clearance(part, T0, cands, floor)]
        for s in grid[1:]:
            T = pose(float(s))
            if (floor and self.below_floor(part, T)) or self._first_hit(part, T, cands):
                return False
            clearance.append(self._clearance(part, T, cands, floor))
        stack = [
            (float(grid[k]), float(grid[k + 1]), clearance[k], clearance[k + 1]) for k in range(n)
        ]
        while stack:
            a, b, ca, cb = stack.pop()
            if ca + cb >= (b - a) * move or (b - a) * move <= self.resolution_m:
                continue
            m = 0.5 * (a + b)
            T = pose(m)
            if (floor and self.below_floor(part, T)) or self._first_hit(part, T, cands):
                return False
            cm = self._clearance(part, T, cands, floor)
            stack += [(a, m, ca, cm), (m, b, cm, cb)]
        return True

    def _clearance(self, part: str, T: NDArray[np.float64], cands: list[str], floor: bool) -> float:
        """How far the part at ``T`` (free) can move before colliding: metres, >= 0."""
        body = self._bodies[part]
        best = np.inf
        if floor:
            z = body.hull_vertices @ T[2, :3] + T[2, 3]
            best = float(z.min()) + self.tolerances.collision_m
        return self._min_distance(part, transform3s(T), cands, best, shrunk=True)

    def _min_distance(
        self, part: str, tf: coal.Transform3s, names, best: float, *, shrunk: bool
    ) -> float:
        """The smallest distance (at most ``best``) from the part (shrunk or whole) to ``names``."""
        for o in names:
            for model in self._models(part, o):
                self.checks += 1
                self._dist_result.clear()
                d = coal.distance(
                    model.mover if shrunk else model.mover_full,
                    tf,
                    model.obstacle,
                    self._bodies[o].tf,
                    self._dist_request,
                    self._dist_result,
                )
                best = min(best, max(0.0, float(d)))
        return float(best)

    def _pose_blocked(
        self, part: str, T: NDArray[np.float64], names: list[str], floor: bool
    ) -> bool:
        if floor and self.below_floor(part, T):
            return True
        return bool(
            self._first_hit(part, T, self._candidates(part, names, self._world_aabb(part, T)))
        )

    def blockers_along(
        self,
        part: str,
        direction: NDArray[np.float64],
        distance_m: float,
        obstacles: Iterable[str],
    ) -> frozenset[str]:
        """The obstacles that, each alone, block translating the part from its final pose.

        The part moves along ``direction`` (3,) over [0, distance_m]; an obstacle blocks when
        the part collides with it anywhere on the way, checked at most ``step_m`` apart and
        only where the two bounding boxes meet. Exact to that step: a graze shallower than
        ``step_m / 2`` between two checks can be missed, so check a chosen motion with
        ``path_free``, which certifies the stretches between checks.
        """
        u = np.asarray(direction, dtype=np.float64)
        u = u / np.linalg.norm(u)
        body = self._bodies[part]
        T0 = body.T_world_part
        box = self._world_aabb(part, T0)
        names = list(dict.fromkeys(o for o in obstacles if o != part))
        blockers = []
        for o in self._candidates(
            part,
            names,
            np.array(
                [
                    np.minimum(box[0], box[0] + distance_m * u),
                    np.maximum(box[1], box[1] + distance_m * u),
                ]
            ),
        ):
            models = self._models(part, o)
            if not models:
                continue
            span = _overlap_interval(box, self._bodies[o].world_aabb, u, distance_m)
            if span is None:
                continue
            if self._sweep_hits(part, models, o, u, span, box):
                blockers.append(o)
        return frozenset(blockers)

    def _sweep_hits(
        self,
        part: str,
        models: tuple[PairModel, ...],
        obstacle: str,
        u: NDArray[np.float64],
        span: tuple[float, float],
        box: NDArray[np.float64],
    ) -> bool:
        """Whether translating the part by s·u, s in ``span``, hits ``obstacle``."""
        T0 = self._bodies[part].T_world_part
        s_lo, s_hi = span
        # Fine steps, only over the span where the bounding boxes meet. Measured on the IKEA
        # set: three times faster than conservative advancement with coal distance queries,
        # which cost more than a collide and rarely allow a long jump inside that span.
        n = max(1, int(np.ceil((s_hi - s_lo) / self.step_m)))
        # Every step's offset, position and bounds at once (the same sums as step by step).
        shifts = np.linspace(s_lo, s_hi, n + 1)[:, None] * u
        places = T0[:3, 3] + shifts
        boxes = (box[None] + shifts[:, None, :]).tolist()
        R = np.ascontiguousarray(T0[:3, :3])
        for t, b in zip(places, boxes, strict=True):
            T = T0.copy()
            T[:3, 3] = t
            if self._pair_collides(models, T, coal.Transform3s(R, t), b, obstacle):
                return True
        return False


def _overlap_interval(
    box: NDArray[np.float64], other: NDArray[np.float64], u: NDArray[np.float64], length: float
) -> tuple[float, float] | None:
    """The range of s in [0, length] where ``box`` (2, 3) moved by s·u meets ``other`` (2, 3).

    None also when the boxes at most touch (within the slack) across an axis the motion
    is parallel to: the parts then stay on their own sides of that plane, and the eroded
    mover never reaches the obstacle (a sliding contact needs no sweep).
    """
    lo, hi = 0.0, length
    for k in range(3):
        a0, a1 = other[0, k] - box[1, k] - AABB_SLACK_M, other[1, k] - box[0, k] + AABB_SLACK_M
        if abs(u[k]) < 1e-12:
            if a0 > -2.0 * AABB_SLACK_M or a1 < 2.0 * AABB_SLACK_M:
                return None
            continue
        s0, s1 = sorted((a0 / u[k], a1 / u[k]))
        lo, hi = max(lo, s0), min(hi, s1)
        if lo > hi:
            return None
    return lo, hi
