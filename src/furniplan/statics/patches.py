"""Contact patches: where the parts of an assembly touch each other and the floor.

A patch is a planar convex region with a unit normal, between two parts or a part and the
floor (z = 0 in the frame the assembly is given in). Faces that face each other give the
regions ``geometry.facing`` clips them to, grouped by plane: one patch per plane of a pair.
Touching where no faces face (a rod along a panel, an edge on a face) gives the hull of
the vertices of either part within the pair's tolerance of the other. Overlaps already in
the model are patches of their own (``statics.overlap``). A part's floor patch is the hull
of its vertices within its tolerance of z = 0.

For rigid bodies a patch's hull corners are enough: normal forces spread over a region can
put their centre anywhere in its hull and no further, so forces at the corners reach
exactly what the region does. (Friction at the corners resists a twist about the normal
a little more than friction spread over the region; ``statics.squeeze`` counts twist
conservatively.)

Two patches of one pair facing opposite ways (a panel in a groove, a part in a slot) are
counted without friction: friction there needs the two walls squeezed together, which an
unfastened joint with its clearance does not do, while the statics could squeeze them as
hard as it liked.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.config import Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import Contact, ContactGraph, analyse_contacts
from furniplan.geometry.facing import Surface, facing_polygons
from furniplan.geometry.part import Part
from furniplan.statics.overlap import overlap_patches
from furniplan.statics.patch import Patch
from furniplan.statics.polygons import hull_in_plane, polygon_area_centroid

# Facing regions whose normals are within this angle share a plane (and a patch).
_SAME_PLANE_COS = float(np.cos(np.radians(5.0)))
_OPPOSED_COS = -_SAME_PLANE_COS
_UP = np.array([0.0, 0.0, 1.0])


def contact_patches(
    assembly: Assembly,
    graph: ContactGraph | None = None,
    tolerances: Tolerances = Tolerances(),  # noqa: B008 - frozen, safe as a default
) -> tuple[Patch, ...]:
    """Every contact patch of ``assembly`` in the pose it is given in.

    graph: its contact graph (``analyse_contacts`` of this assembly and tolerances), made
        here when not given. A pose turned from another changes every patch: compute them
        once per pose.
    """
    graph = graph or analyse_contacts(assembly, tolerances)
    surfaces: dict[str, Surface] = {}
    out: list[Patch] = []
    for c in graph.contacts:
        pa, pb = assembly.part(c.a), assembly.part(c.b)
        if c.overlap_m > 0.0:
            out.extend(overlap_patches(pa, pb, c))
            continue
        for p in (pa, pb):
            if p.name not in surfaces:
                surfaces[p.name] = Surface.of(p.world_mesh)
        tol = max(_tolerance(tolerances, pa, pb), c.gap_m + tolerances.contact_m)
        faces = _face_patches(c, facing_polygons(surfaces[c.a], surfaces[c.b], tol), tol)
        out.extend(_unpinched(faces) or (_edge_patch(c, pa, pb, tol),))
    for part in assembly.parts:
        floor = _floor_patch(part, _tolerance(tolerances, part, part))
        if floor is not None:
            out.append(floor)
    return tuple(out)


def _tolerance(tolerances: Tolerances, pa: Part, pb: Part) -> float:
    """The contact tolerance of a pair, as ``analyse_contacts`` has it."""
    thinner = min(pa.thickness_m, pb.thickness_m)
    return max(tolerances.contact_m, tolerances.contact_relative * thinner)


def _face_patches(
    contact: Contact,
    polygons: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    tol_m: float,
) -> list[Patch]:
    """The facing regions of a pair grouped by plane, a patch per plane."""
    groups: list[list[tuple[NDArray[np.float64], NDArray[np.float64]]]] = []
    for poly, n in polygons:
        for group in groups:
            n0, p0 = group[0][1], group[0][0][0]
            if n @ n0 > _SAME_PLANE_COS and float(np.abs((poly - p0) @ n0).max()) <= tol_m:
                group.append((poly, n))
                break
        else:
            groups.append([(poly, n)])
    patches = []
    for group in groups:
        measured = [polygon_area_centroid(poly, n) for poly, n in group]
        areas = np.array([a for a, _ in measured])
        centroid = areas @ np.array([c for _, c in measured]) / areas.sum()
        normal = areas @ np.array([n for _, n in group])
        normal /= np.linalg.norm(normal)
        points = hull_in_plane(np.concatenate([poly for poly, _ in group]), normal, centroid)
        patches.append(
            Patch(contact.a, contact.b, points, normal, float(areas.sum()), centroid, "face")
        )
    return patches


def _unpinched(patches: list[Patch]) -> list[Patch]:
    """The patches of one pair, those facing another of them the opposite way frictionless."""
    if not patches:
        return []
    normals = np.array([p.normal for p in patches])
    opposed = np.min(normals @ normals.T, axis=1) < _OPPOSED_COS
    return [
        replace(p, frictional=False) if pinched else p
        for p, pinched in zip(patches, opposed.tolist(), strict=True)
    ]


def _edge_patch(contact: Contact, pa: Part, pb: Part, tol_m: float) -> Patch:
    """Touching where no faces face: the vertices of either part within ``tol_m`` of the
    other, in the plane across the contact's normal (the nearest vertex when none is)."""
    ma, mb = pa.world_mesh, pb.world_mesh
    near = [_vertices_near(ma, mb, tol_m), _vertices_near(mb, ma, tol_m)]
    points = np.concatenate(near)
    if len(points) == 0:
        closest, distance, _ = trimesh.proximity.closest_point(mb, ma.vertices)
        k = int(np.argmin(distance))
        points = 0.5 * (closest[k] + ma.vertices[k])[None, :]
    centre = points.mean(axis=0)
    corners = hull_in_plane(points, contact.normal, centre)
    return Patch(contact.a, contact.b, corners, contact.normal, 0.0, corners.mean(axis=0), "edge")


def _vertices_near(mesh: trimesh.Trimesh, other: trimesh.Trimesh, tol_m: float):
    """(n, 3) the vertices of ``mesh`` within ``tol_m`` of ``other``'s surface."""
    v = np.asarray(mesh.vertices)
    lo, hi = other.bounds[0] - tol_m, other.bounds[1] + tol_m
    v = v[np.all((v >= lo) & (v <= hi), axis=1)]
    if len(v) == 0:
        return v
    _, distance, _ = trimesh.proximity.closest_point(other, v)
    return v[distance <= tol_m]


def _floor_patch(part: Part, tol_m: float) -> Patch | None:
    """The part's contact with the floor: its vertices within ``tol_m`` of z = 0 (None when
    it stands higher). Their hull lies in the floor's plane, its area the triangles there."""
    if part.bounds[0, 2] > tol_m:
        return None
    mesh = part.world_mesh
    low = np.asarray(mesh.vertices)[:, 2] <= tol_m
    points = np.asarray(mesh.vertices)[low]
    corners = hull_in_plane(points, _UP, np.zeros(3))
    flat = low[mesh.faces].all(axis=1)
    area = float(mesh.area_faces[flat].sum())
    if area > 0.0:
        centres = np.asarray(mesh.triangles_center)[flat]
        centroid = mesh.area_faces[flat] @ centres / area
        centroid[2] = 0.0
    else:
        centroid = corners.mean(axis=0)
    return Patch(None, part.name, corners, _UP.copy(), area, centroid, "floor")
