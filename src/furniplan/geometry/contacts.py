"""The contact graph: which parts touch, how (gap, overlap, normal, area), and what is odd.

Two parts touch when their gap is at most ``max(contact_m, contact_relative × the thinner
part's thickness)`` or they overlap. For a touching pair the contact normal and area come
from the faces of the two parts that face each other within that tolerance (antiparallel,
coplanar within the tolerance, their overlap measured in the plane); for an overlapping pair
from the intersection solid: its depth is the solid's smallest width, the normal that
width's direction and the area its volume over the depth (the cross-section).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import coal
import networkx as nx
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan import deadline, phase_clock
from furniplan.config import Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, eroded, transform3s, winding_numbers
from furniplan.geometry.facing import Surface, facing_area
from furniplan.geometry.intersection import intersection
from furniplan.geometry.part import Part


@dataclass(frozen=True, eq=False)
class Contact:
    """Two parts that touch, ``a < b`` by name.

    gap_m: separation, metres, >= 0 (0 when touching or overlapping).
    overlap_m: depth of the interpenetration already in the model, 0 if none (or below
        ``Tolerances.overlap_m``).
    normal: (3,) float, unit contact normal in the world frame, pointing from a to b.
    area_m2: estimated contact area: of the faces within tolerance of each other, or the
        overlap's cross-section.
    """

    a: str
    b: str
    gap_m: float
    overlap_m: float
    normal: NDArray[np.float64]
    area_m2: float


@dataclass(frozen=True, eq=False)
class ContactGraph:
    """The parts of an assembly and the contacts between them.

    parts: every part name, in the assembly's order. contacts: one per touching pair.
    warnings: parts touching nothing, overlaps in the model, a graph in several pieces.
    """

    parts: tuple[str, ...]
    contacts: tuple[Contact, ...]
    warnings: tuple[str, ...]

    def contact(self, a: str, b: str) -> Contact | None:
        """The contact of ``a`` and ``b`` (either order), or None when they do not touch."""
        key = (a, b) if a < b else (b, a)
        return self._by_pair.get(key)

    def touching(self, a: str, b: str) -> bool:
        return self.contact(a, b) is not None

    def neighbours(self, name: str) -> frozenset[str]:
        """The parts touching ``name``."""
        return frozenset(self._neighbours.get(name, ()))

    def is_connected(self, names: Iterable[str]) -> bool:
        """Whether the named parts form one piece through contacts among themselves.

        True for fewer than two names.
        """
        group = set(names)
        if len(group) < 2:
            return True
        start = next(iter(group))
        seen, todo = {start}, [start]
        while todo:
            for n in self._neighbours.get(todo.pop(), ()):
                if n in group and n not in seen:
                    seen.add(n)
                    todo.append(n)
        return seen == group

    def to_networkx(self) -> nx.Graph:
        """An undirected graph: a node per part, an edge per contact (attribute ``contact``)."""
        g = nx.Graph()
        g.add_nodes_from(self.parts)
        for c in self.contacts:
            g.add_edge(c.a, c.b, contact=c, gap_m=c.gap_m, overlap_m=c.overlap_m, area_m2=c.area_m2)
        return g

    @property
    def _by_pair(self) -> dict[tuple[str, str], Contact]:
        cached = self.__dict__.get("_pair_index")
        if cached is None:
            cached = {(c.a, c.b): c for c in self.contacts}
            object.__setattr__(self, "_pair_index", cached)
        return cached

    @property
    def _neighbours(self) -> dict[str, set[str]]:
        cached = self.__dict__.get("_neighbour_index")
        if cached is None:
            cached = {}
            for c in self.contacts:
                cached.setdefault(c.a, set()).add(c.b)
                cached.setdefault(c.b, set()).add(c.a)
            object.__setattr__(self, "_neighbour_index", cached)
        return cached


@phase_clock.timed("contacts")
def analyse_contacts(
    assembly: Assembly,
    tolerances: Tolerances = Tolerances(),  # noqa: B008 - frozen, safe as a default
) -> ContactGraph:
    """Find every touching pair of ``assembly`` with its gap, overlap, normal and area.

    Pairs whose bounding boxes are farther apart than their tolerance are skipped without a
    mesh query, so large assemblies stay fast.
    """
    parts = assembly.parts
    names = assembly.names
    worlds = [p.world_mesh for p in parts]
    surfaces = [Surface.of(m) for m in worlds]
    aabbs = np.array([m.bounds for m in worlds])
    thick = np.array([p.thickness_m for p in parts])
    tol = np.maximum(
        tolerances.contact_m, tolerances.contact_relative * np.minimum.outer(thick, thick)
    )
    lo, hi = aabbs[:, 0], aabbs[:, 1]
    apart = np.maximum(lo[:, None, :] - hi[None, :, :], lo[None, :, :] - hi[:, None, :]).max(axis=2)
    cand = np.argwhere(np.triu(apart <= tol, k=1))

    models: dict[int, coal.BVHModelOBBRSS] = {}
    scene = _Scene(assembly, tolerances, worlds, surfaces, models, {})
    contacts: list[Contact] = []
    warnings: list[str] = []
    for n, (i, j) in enumerate(cand):
        deadline.check(f"{n} of {len(cand)} candidate pairs analysed")
        for k in (i, j):
            if k not in models:
                models[k] = bvh(parts[k].mesh)
        contact, note = _pair_contact(scene, int(i), int(j), float(tol[i, j]))
        if contact is not None:
            contacts.append(contact)
            if contact.overlap_m > 0.0:
                warnings.append(
                    f"{contact.a!r} and {contact.b!r} overlap by {contact.overlap_m * 1e3:.1f} mm "
                    "in the model; allowed, never deepened" + (f" ({note})" if note else "")
                )
    touched = {c.a for c in contacts} | {c.b for c in contacts}
    warnings.extend(f"{n!r} touches no other part" for n in names if n not in touched)
    graph = ContactGraph(parts=names, contacts=tuple(contacts), warnings=())
    pieces = list(nx.connected_components(graph.to_networkx()))
    if len(pieces) > 1:
        listed = "; ".join(
            "{" + ", ".join(sorted(p)) + "}" for p in sorted(pieces, key=lambda p: sorted(p)[0])
        )
        warnings.append(f"the contact graph falls apart into {len(pieces)} groups: {listed}")
    return ContactGraph(parts=names, contacts=tuple(contacts), warnings=tuple(warnings))


@dataclass(frozen=True)
class _Scene:
    """The assembly whose contacts are sought, with each part's mesh in the world, its
    flat faces, and its BVH models (full, by index; eroded, by name), made once."""

    assembly: Assembly
    tolerances: Tolerances
    worlds: list[trimesh.Trimesh]
    surfaces: list[Surface]
    models: dict[int, coal.BVHModelOBBRSS]
    eroded_models: dict[str, coal.BVHModelOBBRSS]


def _pair_contact(scene: _Scene, i: int, j: int, tol_m: float) -> tuple[Contact | None, str]:
    """The contact of parts i and j (None when apart, farther than ``tol_m``), and a note
    on how overlap was found."""
    tolerances, worlds, models = scene.tolerances, scene.worlds, scene.models
    pa, pb = scene.assembly.parts[i], scene.assembly.parts[j]
    tf_a, tf_b = transform3s(pa.T_world_part), transform3s(pb.T_world_part)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    gap = max(0.0, float(coal.distance(models[i], tf_a, models[j], tf_b, request, result)))
    nested = gap > 0.0 and _nested(worlds[i], worlds[j])
    if gap > tol_m and not nested:
        return None, ""

    a_to_b = pb.centroid - pa.centroid

    def oriented(n: NDArray[np.float64]) -> NDArray[np.float64]:
        return -n if float(n @ a_to_b) < 0.0 else n

    overlap, area, note = 0.0, 0.0, ""
    normal: NDArray[np.float64] | None = None
    shallow: tuple[NDArray[np.float64], float] | None = None
    if nested or (
        gap == 0.0
        and _penetrates(pa, pb, _eroded_bvh(pa, tolerances, scene.eroded_models), models[j])
    ):
        gap = 0.0
        depth, n, volume, note = intersection(pa, pb)
        if depth >= tolerances.overlap_m:
            overlap, normal, area = depth, oriented(n), volume / depth
        elif depth > 0.0:
            shallow = oriented(n), volume / depth
    if normal is None:
        # Touching, or overlapping less than overlap_m: the faces that face each other.
        area, normal = facing_area(
            scene.surfaces[i], scene.surfaces[j], max(tol_m, gap + tolerances.contact_m)
        )
        if normal is None and shallow is not None:
            normal, area = shallow
        if normal is None:
            p1, p2 = result.getNearestPoint1(), result.getNearestPoint2()
            normal = p2 - p1 if gap > 1e-9 else a_to_b
    normal = np.asarray(normal, dtype=float) / max(float(np.linalg.norm(normal)), 1e-300)
    return Contact(pa.name, pb.name, gap, overlap, normal, float(area)), note


def _penetrates(
    pa: Part, pb: Part, eroded_a: coal.BVHModelOBBRSS, full_b: coal.BVHModelOBBRSS
) -> bool:
    """Whether a sinks into b by more than ``collision_m`` (a's eroded surface crosses b's)."""
    request = coal.CollisionRequest()
    request.enable_contact = False
    request.break_distance = 0.0
    return bool(
        coal.collide(
            eroded_a,
            transform3s(pa.T_world_part),
            full_b,
            transform3s(pb.T_world_part),
            request,
            coal.CollisionResult(),
        )
    )


def _eroded_bvh(
    part: Part, tolerances: Tolerances, cache: dict[str, coal.BVHModelOBBRSS]
) -> coal.BVHModelOBBRSS:
    if part.name not in cache:
        cache[part.name] = bvh(eroded(part.mesh, tolerances.collision_m))
    return cache[part.name]


def _nested(a: trimesh.Trimesh, b: trimesh.Trimesh) -> bool:
    """Whether one mesh lies entirely inside the other (no surface crossing needed)."""
    for inner, outer in ((a, b), (b, a)):
        inside_box = np.all(inner.bounds[0] >= outer.bounds[0]) and np.all(
            inner.bounds[1] <= outer.bounds[1]
        )
        if inside_box and winding_numbers(inner.vertices[:1], outer.triangles)[0] > 0.5:
            return True
    return False
