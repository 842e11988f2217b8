"""``Enclosure``: a proof that a part cannot leave, because the others shut it in.

The sampled removal paths (RRT-Connect) can only fail for want of samples, so a
part left without a motion is not proven stuck. This is the one geometric proof
the sequence planner has: the part lies in a closed cavity of the union of the
parts still present. Its argument:

* a point q of the part, deeper inside it than the collision tolerance, lies in
  the eroded part that every collision check moves;
* q is inside a closed surface of the union U of the obstacles and not inside U,
  so every path from q to a pose clear of the assembly's bounds crosses that
  surface, which lies on some obstacle's surface;
* the eroded part crossing an obstacle's surface is a collision (the check is
  exactly that), so no collision-free motion takes the part out.

The union is made by manifold3d; obstacles that merely touch, or leave a gap,
give no closed surface and so no proof (never a false one). A part that already
overlaps an obstacle in the model (a tenon) is carved free of it by the
collision checks, so it gets no proof either.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import trimesh

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import winding_numbers


@dataclass(eq=False)
class CavityMemo:
    """The tests of one posed assembly: whether each part's centroid is a point the
    checks move (``followable``), and the cavity each union of obstacles shuts a part
    in (None: none), by (part, obstacles)."""

    followable: dict[str, bool] = field(default_factory=dict)
    cavities: dict[tuple[str, frozenset[str]], str | None] = field(default_factory=dict)


class Enclosure:
    """Proofs that a part is shut in by a set of other parts, kept and reused.

    collision_m: the collision tolerance (how deep a moving part may sink).
    overlaps: the ordered pairs (mover, obstacle) overlapping in the model
        (``CollisionWorld.model_overlaps``); None when unknown: then no proof.
    Shut in among S means shut in among every superset of S, and open among S
    open among every subset, so each is kept and reused.
    memo: the unions' answers, shared with the enclosures of other searches of the
        same posed assembly (None: this one's own); which union is tested stays this
        enclosure's, as a fresh one would test it.
    """

    def __init__(
        self,
        assembly: Assembly,
        collision_m: float,
        overlaps: Iterable[tuple[str, str]] | None,
        memo: CavityMemo | None = None,
    ) -> None:
        self.assembly = assembly
        self.collision_m = collision_m
        self.overlaps = None if overlaps is None else frozenset(overlaps)
        self.unions = 0
        self._shut: dict[str, list[tuple[frozenset[str], str]]] = {}
        self._open: dict[str, list[frozenset[str]]] = {}
        self._memo = CavityMemo() if memo is None else memo
        self._point_ok = self._memo.followable

    def proof(self, name: str, obstacles: frozenset[str]) -> str | None:
        """Why ``name`` can never leave while ``obstacles`` stay, or None (not proven)."""
        if self.overlaps is None or not obstacles or not self._followable(name):
            return None
        if any((name, o) in self.overlaps or (o, name) in self.overlaps for o in obstacles):
            return None
        return self._cavity(name, obstacles)

    def _followable(self, name: str) -> bool:
        """Whether the part's centroid lies inside it, deeper than twice the collision
        tolerance: a point of the eroded part the checks move."""
        if name not in self._point_ok:
            part = self.assembly.part(name)
            q = np.asarray(part.centroid, dtype=float)[None]
            own = np.asarray(part.world_mesh.triangles)
            ok = bool(winding_numbers(q, own)[0] > 0.5)
            if ok:
                nearest = trimesh.triangles.closest_point(own, np.repeat(q, len(own), axis=0))
                ok = float(np.linalg.norm(nearest - q, axis=1).min()) > 2.0 * self.collision_m
            self._point_ok[name] = ok
        return self._point_ok[name]

    def _cavity(self, name: str, obstacles: frozenset[str]) -> str | None:
        """Why the centroid of ``name`` lies in a closed cavity of ``obstacles``, or None."""
        for shut, known in self._shut.get(name, []):
            if shut <= obstacles:
                return known
        if any(obstacles <= o for o in self._open.get(name, [])):
            return None
        everyone = frozenset(self.assembly.names) - {name}
        # Open among all the others: open among any subset, one union answers them all.
        if obstacles != everyone and self._cavity(name, everyone) is None:
            return None
        key = (name, obstacles)
        if key in self._memo.cavities:
            text = self._memo.cavities[key]
        else:
            text = self._memo.cavities[key] = self._test(name, obstacles)
        if text is None:
            self._open.setdefault(name, []).append(obstacles)
        else:
            self._shut.setdefault(name, []).append((obstacles, text))
        return text

    def _test(self, name: str, obstacles: frozenset[str]) -> str | None:
        q = np.asarray(self.assembly.part(name).centroid, dtype=float)[None]
        meshes = [self.assembly.part(o).world_mesh for o in sorted(obstacles)]
        self.unions += 1
        union = meshes[0] if len(meshes) == 1 else _union(meshes)
        if union is None or winding_numbers(q, np.asarray(union.triangles))[0] > 0.5:
            return None  # no union, or the centroid inside an obstacle (the model overlaps)
        for shell in union.split(only_watertight=False):
            if not shell.is_watertight:
                continue
            if abs(winding_numbers(q, np.asarray(shell.triangles))[0]) > 0.5:
                walls = [o for o in sorted(obstacles) if _meets(self.assembly, o, shell)]
                return (
                    f"shut in: it lies in a closed cavity of {', '.join(walls)}, "
                    "so no motion takes it out while they stay"
                )
        return None


def _union(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh | None:
    try:
        return trimesh.boolean.union(meshes, engine="manifold")
    except Exception:  # manifold3d refuses meshes that are not volumes: no proof then
        return None


def _meets(assembly: Assembly, name: str, shell: trimesh.Trimesh) -> bool:
    """Whether part ``name``'s bounds meet the cavity wall ``shell``'s (to name the walls)."""
    b, s = assembly.part(name).bounds, shell.bounds
    return bool(np.all(b[0] <= s[1] + 1e-9) and np.all(b[1] >= s[0] - 1e-9))
