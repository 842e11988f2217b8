"""``ModelOverlaps``: how a ``CollisionWorld`` honours the overlap a pair already has in
the model, carved once per pair on first use.

The readings (a owns the overlap, b owns it), their fallbacks (a repaired mesh, a convex
hull, a deeper erosion, no obstacle) and the notes on each pair are described in
``furniplan.geometry.collision``.
"""

from __future__ import annotations

import numpy as np
import trimesh

from furniplan.geometry.coal_mesh import bvh, eroded
from furniplan.geometry.collision_bodies import PairModel
from furniplan.geometry.id_memo import IdMemo
from furniplan.geometry.pair_collision import PairCollision
from furniplan.geometry.poses import invert

# Carvings (or None where the boolean failed), by the two meshes and their relative pose.
_CARVED: IdMemo[tuple[trimesh.Trimesh | None]] = IdMemo(128)


class ModelOverlaps(PairCollision):
    """The checks of a mover against each obstacle, the overlap carvings made on demand."""

    def _carve(self, keep: str, cut: str, offset_m: float = 0.0) -> trimesh.Trimesh | None:
        """``keep \\ cut`` at the final poses, in ``keep``'s frame; None when it fails.

        With ``offset_m``, ``keep`` is eroded and ``cut`` dilated by it first, so the result
        stays ``offset_m`` clear of ``cut`` (eroding a boolean result instead fails on the
        zero-thickness fins booleans of touching solids leave). Made once per pair of
        meshes as they lie in the model: every resting pose turns both alike.
        """
        T_k_c = invert(self._bodies[keep].T_world_part) @ self._bodies[cut].T_world_part
        meshes = (self.assembly.part(keep).mesh, self.assembly.part(cut).mesh)
        key = (id(meshes[0]), id(meshes[1]), np.round(T_k_c, 9).tobytes(), offset_m)
        known = _CARVED.get(key, meshes)
        if known is None:
            known = (self._boolean_difference(keep, cut, T_k_c, offset_m),)
            _CARVED.put(key, meshes, known)
        return known[0]

    def _boolean_difference(
        self, keep: str, cut: str, T_k_c: np.ndarray, offset_m: float
    ) -> trimesh.Trimesh | None:
        kept, cutter = self._volume(keep)[0], self._volume(cut)[0]
        if offset_m > 0.0:
            kept, cutter = self._offset(keep, -offset_m), self._offset(cut, offset_m)
        try:
            return trimesh.boolean.difference(
                [kept, cutter.copy().apply_transform(T_k_c)], engine="manifold"
            )
        except (ValueError, RuntimeError):
            return None

    def _overlap_models(self, a: str, b: str) -> tuple[PairModel, ...]:
        """The checks of moving ``a`` against ``b`` when they overlap at the final pose."""
        body_a, body_b = self._bodies[a], self._bodies[b]
        readings: list[tuple[str, PairModel]] = []
        b_cut = self._carve(b, a)  # a owns the overlap
        if b_cut is not None and len(b_cut.faces):
            readings.append(
                (
                    "mover owns overlap",
                    PairModel(
                        body_a.mover,
                        body_a.full,
                        body_a.mover_triangles,
                        bvh(b_cut),
                        np.asarray(b_cut.triangles),
                    ),
                )
            )
        a_cut = self._carve(a, b)  # b owns the overlap
        a_eroded = self._carve(a, b, self.tolerances.collision_m)
        if a_cut is not None and len(a_cut.faces) and a_eroded is not None and len(a_eroded.faces):
            readings.append(
                (
                    "obstacle owns overlap",
                    PairModel(
                        bvh(a_eroded),
                        bvh(a_cut),
                        np.asarray(a_eroded.triangles),
                        body_b.full,
                        body_b.volume_triangles,
                    ),
                )
            )
        if (b_cut is not None and not len(b_cut.faces)) or (
            a_cut is not None and not len(a_cut.faces)
        ):
            # b inside a: nothing of b is left to hit. a inside b: a hidden part (a fastener
            # modelled inside its panel) that could never move; it moves with its host.
            self._notes[(a, b)] = "ignored (one part lies inside the other)"
            return ()
        clear = [(how, m) for how, m in readings if not self._at_final_collides((m,), a, b)]
        replaced = {self._volume(a)[1], self._volume(b)[1]} - {"mesh"}
        suffix = f" ({sorted(replaced)[0]})" if replaced else ""
        if len(clear) == 2:
            self._notes[(a, b)] = "carved" + suffix
            return tuple(m for _, m in clear)
        if len(clear) == 1:
            self._notes[(a, b)] = f"carved ({clear[0][0]})" + suffix
            return (clear[0][1],)
        # Fall back to eroding a further for this pair: the smallest depth clearing the pose.
        part_a = self.assembly.part(a)
        lo_m, hi_m = self.tolerances.collision_m, 0.45 * part_a.thickness_m
        if hi_m <= lo_m or self._erosion_collides(a, b, hi_m):
            self._notes[(a, b)] = "ignored"
            return ()
        for _ in range(12):
            mid = 0.5 * (lo_m + hi_m)
            lo_m, hi_m = (lo_m, mid) if not self._erosion_collides(a, b, mid) else (mid, hi_m)
        self._notes[(a, b)] = f"eroded by {hi_m * 1e3:.2f} mm"
        return (self._eroded_model(a, b, hi_m),)

    def _eroded_model(self, a: str, b: str, depth_m: float) -> PairModel:
        mover = eroded(self.assembly.part(a).mesh, depth_m)
        body_a, body_b = self._bodies[a], self._bodies[b]
        return PairModel(
            bvh(mover),
            body_a.full,
            np.asarray(mover.triangles),
            body_b.full,
            body_b.volume_triangles,
        )

    def _erosion_collides(self, a: str, b: str, depth_m: float) -> bool:
        return self._at_final_collides((self._eroded_model(a, b, depth_m),), a, b)

    # ----------------------------------------------------------------- core test

    def _models(self, part: str, obstacle: str) -> tuple[PairModel, ...]:
        """The checks of ``part`` moving against ``obstacle``; overlap carvings made on demand."""
        key = (part, obstacle)
        if key not in self._pairs:
            if key in self._overlapping:
                self._pairs[key] = self._overlap_models(part, obstacle)
            else:
                self._pairs[key] = (self._default(part, obstacle),)
        return self._pairs[key]

    @property
    def pair_notes(self) -> dict[tuple[str, str], str]:
        """How each ordered pair (mover, obstacle) overlapping in the model is honoured."""
        for a, b in sorted(self._overlapping):
            self._models(a, b)
        return dict(self._notes)

    @property
    def model_overlaps(self) -> frozenset[tuple[str, str]]:
        """The ordered pairs (mover, obstacle) that collide at their final poses unless
        their overlap is honoured (no carving is made to answer this)."""
        return frozenset(self._overlapping)
