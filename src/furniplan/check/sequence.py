"""``check_disassembly``: an independent check of a ``DisassemblyPlan``.

Written apart from the planner on purpose: it imports neither
``furniplan.geometry.collision`` nor ``furniplan.sequence`` (it reads the plan's
sequence through the protocols below), builds its own coal BVHs (``solids``),
and confirms every coal hit with an exact mesh boolean (manifold3d). The
boolean is needed because coal's triangle tests report exactly coincident faces
(a panel resting on another of the same footprint, boxes side by side with
flush tops) as colliding even with a negative security margin; the boolean
shows such a hit to be a zero-volume contact.

A collision is an intersection thicker than ``tolerances.collision_m``, where
the thickness of an intersection piece is ``2 * volume / surface area`` (exact
for a thin slab). For a pair that already overlaps in the model (dowels,
tenons, modelling error) only the part of the intersection outside the
original overlap counts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import manifold3d
import networkx as nx
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from furniplan.check.solids import (
    coal_hit,
    enters_box,
    placed,
    rotation_ok,
    sample_path,
    solid_of,
    sphere_near_boxes,
    thickness_m,
    world_aabb,
)
from furniplan.config import Tolerances
from furniplan.geometry.assembly import Assembly


class RemovalRecord(Protocol):
    """What the checker reads of one removal path (a plan's ``RemovalPath``)."""

    @property
    def part(self) -> str: ...
    @property
    def poses(self) -> NDArray[np.float64]: ...
    @property
    def obstacles(self) -> tuple[str, ...]: ...


class SequenceRecord(Protocol):
    """What the checker reads of a disassembly plan (a plan's ``DisassemblyPlan``)."""

    @property
    def removal_order(self) -> tuple[str, ...]: ...
    @property
    def paths(self) -> tuple[RemovalRecord, ...]: ...
    @property
    def contact_rule(self) -> str: ...
    @property
    def T_world_assembly(self) -> NDArray[np.float64]: ...


FLOOR_TOL_M = 1.0e-4
"""A part may reach this far below the floor z = 0 (numerical slack)."""

MAX_STEP_M = 5.0e-3
"""No point of a moving part moves more than this between two checks."""

POSE_TOL_M = 1.0e-6
POSE_TOL_RAD = 1.0e-6
"""A path starts at the final pose when its first pose is within these."""


class _Checker:
    """One check of one plan; holds the per-part solids and final-pose data."""

    def __init__(self, assembly: Assembly, plan: SequenceRecord, tol: Tolerances) -> None:
        self.assembly = assembly
        self.plan = plan
        self.tol = tol
        self.parts = {p.name: p for p in assembly.parts}
        self.solids = {n: solid_of(p) for n, p in self.parts.items()}
        T_plan = np.asarray(plan.T_world_assembly, dtype=float)
        self.final = {n: T_plan @ p.T_world_part for n, p in self.parts.items()}
        self.aabb = {n: world_aabb(self.solids[n], self.final[n]) for n in self.parts}
        self.step_m = min(
            MAX_STEP_M, tol.motion_step_fraction * min(p.thickness_m for p in assembly.parts)
        )
        self.overlaps = self._model_overlaps()
        self.touching = self._contact_graph()

    def _pairs_near(self, gap_m: float) -> list[tuple[str, str]]:
        names = sorted(self.parts)
        out = []
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                lo = np.maximum(self.aabb[a][0], self.aabb[b][0])
                hi = np.minimum(self.aabb[a][1], self.aabb[b][1])
                if np.all(lo - hi <= gap_m):
                    out.append((a, b))
        return out

    def _model_overlaps(self) -> dict[frozenset[str], manifold3d.Manifold]:
        """Pairs that interpenetrate at their final poses, with their overlap (world frame)."""
        out = {}
        for a, b in self._pairs_near(0.0):
            sa, sb = self.solids[a], self.solids[b]
            # A boolean for every pair, not only coal hits: coal finds no crossing
            # triangles when one part lies wholly inside the other.
            both = placed(sa, self.final[a]) ^ placed(sb, self.final[b])
            if thickness_m(both) > self.tol.collision_m:
                out[frozenset((a, b))] = both
        return out

    def contact_tol_m(self, a: str, b: str) -> float:
        thinnest = min(self.parts[a].thickness_m, self.parts[b].thickness_m)
        return max(self.tol.contact_m, self.tol.contact_relative * thinnest)

    def _contact_graph(self) -> nx.Graph:
        """Parts as nodes; an edge where the final-pose gap is within the contact tolerance."""
        graph = nx.Graph()
        graph.add_nodes_from(self.parts)
        for a, b in self._pairs_near(max(self.contact_tol_m(n, n) for n in self.parts)):
            margin = self.contact_tol_m(a, b)
            if coal_hit(self.solids[a], self.final[a], self.solids[b], self.final[b], margin):
                graph.add_edge(a, b)
        return graph

    def _collision_depth_m(self, moving: str, T: NDArray, obstacle: str) -> float:
        """Thickness of the new intersection of ``moving`` at ``T`` with ``obstacle`` (0: none)."""
        sm, so = self.solids[moving], self.solids[obstacle]
        original = self.overlaps.get(frozenset((moving, obstacle)))
        # An overlapping pair skips coal: a part buried in another crosses no surface.
        if original is None and not coal_hit(
            sm, T, so, self.final[obstacle], -self.tol.collision_m
        ):
            return 0.0
        meet = placed(sm, T) ^ placed(so, self.final[obstacle])
        if original is not None:
            meet = meet - original
        return thickness_m(meet)

    def check(self) -> list[str]:
        errors = self._check_order()
        if errors:
            return errors
        order = self.plan.removal_order
        errors += self._check_stage("before any removal", order)
        for i, (name, path) in enumerate(zip(order, self.plan.paths, strict=True)):
            remaining = order[i + 1 :]
            label = f"step {i} (remove {name!r})"
            errors += self._check_path(label, name, path, remaining)
            errors += self._check_stage(f"after {label}", remaining)
        last = order[-1]
        z_min = float(world_aabb(self.solids[last], self.final[last])[0, 2])
        if abs(z_min) > self.contact_tol_m(last, last):
            errors.append(
                f"floor rule: the last part removed, {last!r}, does not rest on the floor "
                f"(lowest point z = {z_min * 1000:.2f} mm)"
            )
        return errors

    def _check_order(self) -> list[str]:
        order = self.plan.removal_order
        errors = []
        seen: set[str] = set()
        for name in order:
            if name not in self.parts:
                errors.append(f"removal order names {name!r}, which is not a part")
            elif name in seen:
                errors.append(f"removal order removes {name!r} more than once")
            seen.add(name)
        missing = sorted(set(self.parts) - seen)
        if missing:
            errors.append(f"removal order never removes {', '.join(map(repr, missing))}")
        path_parts = tuple(p.part for p in self.plan.paths)
        if path_parts != tuple(order):
            errors.append(
                f"paths are for {list(path_parts)}, not one per part in removal order {list(order)}"
            )
        return errors

    def _check_stage(self, label: str, remaining: Sequence[str]) -> list[str]:
        """The contact rule on the parts still present."""
        if len(remaining) < 2:
            return []
        sub = self.touching.subgraph(remaining)
        rule = self.plan.contact_rule
        if rule == "connected":
            groups = sorted(sorted(c) for c in nx.connected_components(sub))
            if len(groups) > 1:
                return [
                    f"contact rule 'connected' {label}: the remaining parts fall into "
                    f"{len(groups)} separate groups: {groups}"
                ]
            return []
        if rule == "paper":
            if len(remaining) <= 2:
                return []
            lonely = sorted(n for n in remaining if sub.degree(n) == 0)
            if lonely:
                return [f"contact rule 'paper' {label}: {lonely} touch no other remaining part"]
            return []
        return [f"unknown contact rule {rule!r}; expected 'connected' or 'paper'"]

    def _check_path(
        self, label: str, name: str, path: RemovalRecord, remaining: Sequence[str]
    ) -> list[str]:
        poses = np.asarray(path.poses, dtype=float)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or len(poses) < 2:
            return [f"{label}: path poses have shape {poses.shape}, expected (k >= 2, 4, 4)"]
        if not np.isfinite(poses).all():
            return [f"{label}: path holds non-finite poses"]
        bad = [k for k in range(len(poses)) if not rotation_ok(poses[k])]
        if bad:
            return [f"{label}: path poses {bad[:5]} are not rigid transforms"]
        errors = []
        if set(path.obstacles) != set(remaining):
            errors.append(
                f"{label}: path lists obstacles {sorted(path.obstacles)} but the parts still "
                f"present are {sorted(remaining)}"
            )
        T_home = self.final[name]
        offset = float(np.linalg.norm(poses[0][:3, 3] - T_home[:3, 3]))
        turn = float(
            np.linalg.norm(Rotation.from_matrix(T_home[:3, :3].T @ poses[0][:3, :3]).as_rotvec())
        )
        if offset > POSE_TOL_M or turn > POSE_TOL_RAD:
            errors.append(
                f"{label}: path starts {offset * 1000:.3f} mm and {np.degrees(turn):.4f} deg "
                "away from the part's final pose"
            )
        solid = self.solids[name]
        samples, segment = sample_path(poses, solid.radius, self.step_m)

        z_low = np.array([float((solid.hull_vertices @ T[2, :3] + T[2, 3]).min()) for T in samples])
        below = np.flatnonzero(z_low < -FLOOR_TOL_M)
        if len(below):
            j = int(below[0])
            errors.append(
                f"{label}: goes below the floor at sample {j}/{len(samples)} "
                f"(segment {segment[j]}, lowest point z = {z_low[j] * 1000:.2f} mm)"
            )

        if remaining:
            boxes = np.array([self.aabb[n] for n in remaining])
            centres = samples[:, :3, :3] @ solid.centre + samples[:, :3, 3]
            near = sphere_near_boxes(centres, solid.radius, boxes)
            for o, obstacle in enumerate(remaining):
                for j in map(int, np.flatnonzero(near[:, o])):
                    depth = self._collision_depth_m(name, samples[j], obstacle)
                    if depth > self.tol.collision_m:
                        errors.append(
                            f"{label}: collides with {obstacle!r} at sample {j}/{len(samples)} "
                            f"(segment {segment[j]}, position {np.round(samples[j][:3, 3], 4)}, "
                            f"intersection {depth * 1000:.2f} mm thick)"
                        )
                        break
            lo, hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
            if enters_box(solid, samples[-1], lo, hi, self.tol.collision_m):
                errors.append(
                    f"{label}: the path ends inside the remaining parts' bounding box "
                    f"(end position {np.round(samples[-1][:3, 3], 4)})"
                )
        return errors


def check_disassembly(
    assembly: Assembly, plan: SequenceRecord, tolerances: Tolerances | None = None
) -> list[str]:
    """Every way ``plan`` fails to disassemble ``assembly``; empty when the plan is valid.

    Path poses are ``T_world_part`` of each part's body frame (the frame of its
    mesh in ``assembly``, as loaded) in the plan's world, after
    ``plan.T_world_assembly``; for "as-is" plans they are plain ``T_world_part``
    poses of ``assembly``'s parts.

    Checks: each part removed exactly once, one path per removal; each path
    starts at the part's final pose (``plan.T_world_assembly @ T_world_part``),
    stays above the floor, collides with no part still present (replayed at
    steps of at most ``min(5 mm, motion_step_fraction * thinnest part)``) and
    ends clear of the remaining parts' bounding box; the plan's contact rule
    holds at every stage; the last part removed rests on the floor.
    """
    return _Checker(assembly, plan, tolerances or Tolerances()).check()
