"""Suction grasps: where a vacuum cup can hold a part, ranked best first.

A grasp point is a point of one of the part's planar faces where the whole cup
disc lies on that flat region (holes and notches included, with a margin) and
where the tool fits at the final pose: a cylinder of the cup's radius along the
outward normal, as long as the tool, is free of the other parts, of the floor
and of the part itself. The tool's z axis points into the part along the
inward normal; the spin about it is sampled.

Ranking (higher is better): near the projection of the part's centroid onto
the face (small lever arm, low torque on the cup), far from the face's edges,
on a large face; and, more weakly, on a face turned away from the assembly's
centroid and upwards at the final pose, where the arms (above the floor,
outside the assembly) reach it from.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Concatenate, ParamSpec, TypeVar

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, transform3s, winding_numbers
from furniplan.geometry.part import Part, PlanarFace
from furniplan.geometry.touching import Touching
from furniplan.robot.grasp import Grasp

# Score weights: lever arm (normalised by the part's size), edge distance
# (normalised by the cup radius, saturating at one radius), face area
# (normalised by the part's largest face).
W_LEVER = 1.0
W_EDGE = 0.5
W_AREA = 0.5
# Weaker preferences: outward normal away from the assembly centroid, and up.
W_OUT = 0.25
W_UP = 0.25

# Coplanarity accepted when collecting a face's triangles: real meshes are not
# exactly flat, and a cup lip absorbs well under a millimetre.
_COPLANAR_COS = float(np.cos(np.radians(2.0)))
_COPLANAR_M = 5.0e-4


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One suction grasp and how good it is.

    grasp: the grasp (``T_part_tcp`` (4, 4) and ``face_index``).
    score: higher is better (see the module docstring).
    point: (3,) float, the cup centre on the face, part frame, metres.
    """

    grasp: Grasp
    score: float
    point: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class _Region:
    """A planar face in its own 2D frame (origin at the face centroid).

    basis: (3, 3) rows u, v, n (n the outward normal), part frame.
    triangles: (t, 3, 2) the face's coplanar triangles in (u, v).
    boundary: (s, 2, 2) the region's true boundary segments (outer and holes).
    outline: (k, 2) the face's outer outline.
    """

    basis: NDArray[np.float64]
    origin: NDArray[np.float64]
    triangles: NDArray[np.float64]
    boundary: NDArray[np.float64]
    outline: NDArray[np.float64]

    def to_part(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.origin + uv @ self.basis[:2]

    @property
    def extents(self) -> NDArray[np.float64]:
        """(2,) the outline's size along u and v (u along its longest edge)."""
        return np.ptp(self.outline, axis=0)


@dataclass(frozen=True, eq=False)
class _FaceReport:
    """What one face offers: where the cup fits, how good each point is, what blocks it.

    uv: (m, 2) points where the disc fits on the face; score: (m,) their scores;
    free: (m,) the tool was found free there; blockers: what blocked the others.
    """

    index: int
    region: _Region | None
    uv: NDArray[np.float64]
    score: NDArray[np.float64]
    free: NDArray[np.bool_]
    blockers: frozenset[str]
    layout: _FaceLayout | None = None

    @staticmethod
    def empty(index: int, region: _Region | None = None) -> _FaceReport:
        none = np.zeros(0)
        return _FaceReport(index, region, np.zeros((0, 2)), none, none.astype(bool), frozenset())


@dataclass(frozen=True, eq=False)
class _Obstacles:
    """The other parts (coal BVHs at their final poses) and the part itself."""

    names: tuple[str, ...]
    parts: tuple[Part, ...]
    models: tuple[coal.BVHModelOBBRSS, ...]
    poses: tuple[coal.Transform3s, ...]
    bounds: NDArray[np.float64]  # (n, 2, 3) world bounds
    self_model: coal.BVHModelOBBRSS
    triangles: tuple[NDArray[np.float64], ...]  # (f, 3, 3) per part, world axes, part origin
    poses_np: NDArray[np.float64]  # (n, 3) part origins in the world

    @staticmethod
    def build(part: Part, assembly: Assembly, present: tuple[str, ...] | None) -> _Obstacles:
        others = [
            p
            for p in assembly.parts
            if p.name != part.name and (present is None or p.name in present)
        ]
        return _Obstacles(
            names=tuple(p.name for p in others),
            parts=tuple(others),
            models=tuple(_bvh_of(p) for p in others),
            poses=tuple(transform3s(p.T_world_part) for p in others),
            bounds=np.array([p.bounds for p in others]).reshape(-1, 2, 3),
            self_model=_bvh_of(part),
            triangles=tuple(_world_axes_triangles(p) for p in others),
            poses_np=np.array([p.T_world_part[:3, 3] for p in others]).reshape(-1, 3),
        )


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _per_part(fn: Callable[Concatenate[Part, _P], _R]) -> Callable[Concatenate[Part, _P], _R]:
    """``fn`` remembered per part and arguments while the part lives (a batch worker
    planning assembly after assembly keeps none of the earlier ones)."""
    memo: weakref.WeakKeyDictionary[Part, dict] = weakref.WeakKeyDictionary()

    def cached(part: Part, *args: _P.args, **kwargs: _P.kwargs) -> _R:
        mine = memo.setdefault(part, {})
        key = (args, tuple(sorted(kwargs.items())))
        if key not in mine:
            mine[key] = fn(part, *args, **kwargs)
        return mine[key]

    return cached


@_per_part
def _bvh_of(part: Part) -> coal.BVHModelOBBRSS:
    return bvh(part.mesh)


@_per_part
def _world_axes_triangles(part: Part) -> NDArray[np.float64]:
    """(f, 3, 3) the part's triangles turned to the world's axes, about its origin."""
    return np.asarray(part.mesh.triangles) @ part.T_world_part[:3, :3].T


def grasp_candidates(
    part: Part,
    assembly: Assembly,
    contacts: Touching | None = None,
    *,
    cup_diameter_m: float = 0.05,
    spins: int = 4,
    seed: int = 0,
    tool_length_m: float = 0.12,
    margin_m: float = 0.003,
    clearance_m: float = 0.003,
    points_per_face: int = 4,
    present: tuple[str, ...] | None = None,
) -> tuple[GraspCandidate, ...]:
    """Suction grasps of ``part`` at its final pose in ``assembly``, best first.

    part: the part to grasp; assembly: all parts at their final poses.
    contacts: the contact graph; only used to name touching parts in
        explanations (the tool check itself is geometric, against every part).
    cup_diameter_m: the suction cup's diameter; the disc must lie on the flat
        face at least ``margin_m`` from its edges and holes.
    spins: how many spins about the face normal per point, evenly spaced from
        the face's longest edge.
    seed: breaks ties between equally good points, repeatably.
    tool_length_m: the tool's length from cup face to flange; a cylinder of
        the cup's radius that long, along the outward normal, must stay
        ``clearance_m`` away from the other parts and the floor.
    points_per_face: at most this many points per face, each at least a cup
        radius from the others.
    present: only these other parts are obstacles (default: all of them). The
        tool must be free of the parts present while the arm holds the part.

    Returns at most ``points_per_face * spins`` candidates per face; () when
    the cup fits on no exposed face (``explain_no_grasp`` says why).
    """
    if spins < 1:
        raise ValueError(f"spins must be at least 1, got {spins}")
    check = _Check(cup_diameter_m, tool_length_m, margin_m, clearance_m)
    reports = _face_reports(part, assembly, check, present, points_per_face, seed)
    out: list[GraspCandidate] = []
    for rep in reports:
        free = np.flatnonzero(rep.free)
        if not len(free):
            continue
        assert rep.layout is not None
        out += (c for i in free.tolist() for c in _point_candidates(rep.layout, i, spins))
    out.sort(key=lambda c: -c.score)
    return tuple(out)


def _point_candidates(lay: _FaceLayout, i: int, spins: int) -> tuple[GraspCandidate, ...]:
    """The candidates at point ``i`` of a face, one per spin: the same objects whenever
    asked again (they depend only on the layout), their arrays read-only."""
    known = lay.candidates.get((spins, i))
    if known is None:
        poses = lay.candidates.get(spins)
        if poses is None:
            # Every point's cup centre and spun TCP poses at once: the spins' rotations
            # are the same at every point of the face.
            assert lay.region is not None
            points = lay.region.origin + lay.uv @ lay.region.basis[:2]
            Ts = np.repeat(_tcp_poses(lay.region.basis, np.zeros(3), spins)[None], len(points), 0)
            Ts[:, :, :3, 3] = points[:, None, :]
            points.setflags(write=False)
            Ts.setflags(write=False)
            poses = lay.candidates[spins] = (points, Ts)
        points, Ts = poses
        score = float(lay.score[i])
        known = lay.candidates[(spins, i)] = tuple(
            GraspCandidate(Grasp(T, lay.index), score, points[i]) for T in Ts[i]
        )
    return known


def exposed_faces(
    part: Part,
    assembly: Assembly,
    contacts: Touching | None = None,
    *,
    probe_diameter_m: float = 0.01,
    tool_length_m: float = 0.12,
    clearance_m: float = 0.003,
    present: tuple[str, ...] | None = None,
) -> tuple[int, ...]:
    """Indices into ``part.planar_faces`` of the faces a tool can reach at the final pose.

    A face is exposed when some disc of ``probe_diameter_m`` on it has a free
    straight way out along its normal (``tool_length_m`` long, ``clearance_m``
    from the other parts and the floor). Faces lying on the floor or against a
    neighbour, and faces too small for the probe, are not exposed.
    """
    check = _Check(probe_diameter_m, tool_length_m, 0.0, clearance_m)
    reports = _face_reports(part, assembly, check, present, 1, 0)
    return tuple(r.index for r in reports if r.free.any())


def explain_no_grasp(
    part: Part,
    assembly: Assembly,
    contacts: Touching | None = None,
    *,
    cup_diameter_m: float = 0.05,
    tool_length_m: float = 0.12,
    margin_m: float = 0.003,
    clearance_m: float = 0.003,
    present: tuple[str, ...] | None = None,
) -> str:
    """Why ``grasp_candidates`` (same options) finds nothing for ``part``; "" when it finds one."""
    return explain_no_grasp_proof(
        part, assembly, contacts, cup_diameter_m=cup_diameter_m, tool_length_m=tool_length_m,
        margin_m=margin_m, clearance_m=clearance_m, present=present,
    )[0]  # fmt: skip


def explain_no_grasp_proof(
    part: Part,
    assembly: Assembly,
    contacts: Touching | None = None,
    *,
    cup_diameter_m: float = 0.05,
    tool_length_m: float = 0.12,
    margin_m: float = 0.003,
    clearance_m: float = 0.003,
    present: tuple[str, ...] | None = None,
) -> tuple[str, bool]:
    """``explain_no_grasp``'s reason, and whether it is a fact of the faces' shapes
    (no flat face, none wide enough for the cup) rather than of the places sampled
    on them (every sampled place covered)."""
    label = f"part {part.name!r}"
    cup = f"{cup_diameter_m * 1e3:.0f} mm suction cup"
    if not part.planar_faces:
        return f"{label} has no flat face for the {cup}", True
    check = _Check(cup_diameter_m, tool_length_m, margin_m, clearance_m)
    reports = _face_reports(part, assembly, check, present, 1, 0)
    if any(r.free.any() for r in reports):
        return "", False
    fitting = [r for r in reports if len(r.uv)]
    if not fitting:
        exposed = set(
            exposed_faces(
                part,
                assembly,
                tool_length_m=tool_length_m,
                clearance_m=clearance_m,
                present=present,
            )
        )
        pool = [r for r in reports if r.index in exposed] or reports
        best = max(pool, key=lambda r: part.planar_faces[r.index].area_m2)
        which = "exposed flat face" if best.index in exposed else "flat face"
        return (
            f"{label}: largest {which} {_size_mm(part, best.index)} is too narrow for the "
            f"{cup}, which needs a {cup_diameter_m * 1e3 + 2 * margin_m * 1e3:.0f} mm flat disc "
            "free of edges and holes (a smaller cup, `--cup MM`, may fit)"
        ), True
    faces = "; ".join(
        f"face {r.index} ({_size_mm(part, r.index)}, "
        f"normal {_axis_name(part.planar_faces[r.index].normal)}) "
        f"by {', '.join(sorted(r.blockers))}"
        for r in fitting
    )
    touching = sorted(contacts.neighbours(part.name)) if contacts is not None else []
    touch = f"; it touches {', '.join(repr(t) for t in touching)}" if touching else ""
    return (
        f"{label}: every flat face wide enough for the {cup} is covered at the final pose "
        f"(tool {tool_length_m * 1e3:.0f} mm long, {clearance_m * 1e3:.0f} mm clearance): "
        f"{faces}{touch}"
    ), False


@dataclass(frozen=True)
class _Check:
    """The tool being fitted: cup diameter, tool length, edge margin, clearance (metres)."""

    cup_diameter_m: float
    tool_length_m: float
    margin_m: float
    clearance_m: float

    @property
    def radius(self) -> float:
        return 0.5 * self.cup_diameter_m


@dataclass(frozen=True, eq=False)
class _FaceLayout:
    """One face's candidate points before any other part is looked at: they depend
    only on the part (its shape and pose), the cup and which way is out of the
    assembly, so they are worked out once per part and cup (``_layouts``).

    uv: (m, 2) points where the disc fits; score: (m,); order: best first.
    hit: (tool length, clearance, obstacle) -> (m,) int8 whether the tool at each
        point meets the obstacle (1), does not (0), or not yet known (-1): another
        part (at its pose; a weak reference, so the layout keeps no other part
        alive), or None for the part itself; filled as points are tried, so each
        pair is checked once per plan.
    tools: (point index, tool length, clearance) -> ``_tool_at``'s tool there.
    boxes: (tool length, clearance) -> ``_tool_boxes`` of every point.
    near: radius -> the points sorted along u, their u, and the neighbours found
        (``_neighbours``).
    candidates: (spins, point index) -> ``_point_candidates``; spins -> every
        point's cup centre and spun TCP poses.
    """

    index: int
    region: _Region | None
    uv: NDArray[np.float64]
    score: NDArray[np.float64]
    order: NDArray[np.int64]
    hit: dict[tuple[float, float, weakref.ref[Part] | None], NDArray[np.int8]]
    tools: dict[tuple[int, float, float], tuple]
    boxes: dict[tuple[float, float], tuple[NDArray[np.bool_], NDArray, NDArray]]
    near: dict[float, tuple[NDArray[np.int64], NDArray[np.float64], dict]]
    candidates: dict[object, tuple]


def _neighbours(lay: _FaceLayout, r: float, i: int) -> NDArray[np.int64]:
    """The points of the face less than ``r`` from point ``i`` (itself included)."""
    known = lay.near.get(r)
    if known is None:
        by_u = np.argsort(lay.uv[:, 0], kind="stable")
        known = lay.near[r] = (by_u, lay.uv[by_u, 0], {})
    by_u, u, found = known
    near = found.get(i)
    if near is None:
        # Only points less than r apart along u can be; a little more, for rounding.
        slack = r * (1.0 + 1e-9)
        lo, hi = np.searchsorted(u, [lay.uv[i, 0] - slack, lay.uv[i, 0] + slack])
        cand = by_u[lo:hi]
        near = found[i] = cand[np.linalg.norm(lay.uv[cand] - lay.uv[i], axis=1) < r]
    return near


def _face_reports(
    part: Part,
    assembly: Assembly,
    check: _Check,
    present: tuple[str, ...] | None,
    want: int,
    seed: int,
) -> list[_FaceReport]:
    """Per planar face: where the disc fits, the score there, and where the tool is free.

    Points are tried best first; points within a cup radius of one already
    found free are skipped, and a face stops after ``want`` free points.
    """
    r = check.radius
    away = part.centroid - assembly.volume_centroid()
    away = away / max(float(np.linalg.norm(away)), 1e-12)
    layouts = _layouts(part, tuple(float(a) for a in away), r, r + check.margin_m, seed)
    obstacles: _Obstacles | None = None
    reports: list[_FaceReport] = []
    for lay in layouts:
        uv = lay.uv
        if lay.region is None or not len(uv):
            reports.append(_FaceReport.empty(lay.index, lay.region))
            continue
        if obstacles is None:
            obstacles = _Obstacles.build(part, assembly, present)
        free = np.zeros(len(uv), dtype=bool)
        # Within a cup radius of a point found free: skipped.
        covered = np.zeros(len(uv), dtype=bool)
        n_free = 0
        blockers: set[str] = set()
        tool_hits = _ToolHits(part, lay, check, obstacles)
        for i in lay.order.tolist():
            if covered[i]:
                continue
            deadline.check(f"grasps of {part.name!r}: tool clearance on face {lay.index}")
            hits = tool_hits.blockers(i)
            blockers |= hits
            if not hits:
                free[i] = True
                covered[_neighbours(lay, r, i)] = True
                n_free += 1
                if n_free >= want:
                    break
        reports.append(
            _FaceReport(lay.index, lay.region, uv, lay.score, free, frozenset(blockers), lay)
        )
    return reports


@_per_part
def _layouts(
    part: Part, away: tuple[float, ...], r: float, inset: float, seed: int
) -> tuple[_FaceLayout, ...]:
    """Each planar face's candidate points, scores and order (see ``_FaceLayout``)."""
    rng = np.random.default_rng(seed)
    size = float(np.linalg.norm(np.ptp(part.mesh.vertices, axis=0)))
    max_area = max((f.area_m2 for f in part.planar_faces), default=1.0)
    none, out = np.zeros((0, 2)), []
    for index, face in enumerate(part.planar_faces):
        deadline.check(f"grasps of {part.name!r}: {index} of {len(part.planar_faces)} faces")
        region = None
        if face.area_m2 >= np.pi * inset**2:  # cheaper than the outline test below
            region = _region(part, face, 2.0 * inset)
        if region is None or len(region.triangles) == 0:
            out.append(
                _FaceLayout(
                    index, region, none, none[:, 0], none[:, 0].astype(int), {}, {}, {}, {}, {}
                )
            )
            continue
        # The centroid of the part (the part frame's origin) projected onto the face.
        c_uv = (-region.origin) @ region.basis[:2].T
        uv = _grid(region, inset, np.array([c_uv, [0.0, 0.0]]))
        edge = _region_clearance(region, uv)
        uv, edge = uv[edge >= inset], edge[edge >= inset]
        n_world = part.T_world_part[:3, :3] @ region.basis[2]
        lever = np.linalg.norm(uv - c_uv, axis=1)
        score = (
            W_LEVER * (1.0 - lever / size)
            + W_EDGE * np.minimum((edge - r) / max(r, 1e-9), 1.0)
            + W_AREA * face.area_m2 / max_area
            + W_OUT * float(n_world @ np.asarray(away))
            + W_UP * float(n_world[2])
        )
        order = np.argsort(-(score + 1e-9 * rng.random(len(score))), kind="stable")
        out.append(_FaceLayout(index, region, uv, score, order, {}, {}, {}, {}, {}))
    return tuple(out)


def _region(part: Part, face: PlanarFace, min_width_m: float) -> _Region:
    """The face in a 2D frame on it; with its coplanar triangles and true boundary
    only when its outline is at least ``min_width_m`` wide both ways (else empty).
    """
    n = face.normal / np.linalg.norm(face.normal)
    outline3 = face.outline
    edges = np.roll(outline3, -1, axis=0) - outline3
    edges -= np.outer(edges @ n, n)
    u = edges[int(np.argmax(np.linalg.norm(edges, axis=1)))]
    u /= np.linalg.norm(u)
    basis = np.array([u, np.cross(n, u), n])
    origin = np.asarray(face.centroid, dtype=float)
    outline = (outline3 - origin) @ basis[:2].T
    if np.ptp(outline, axis=0).min() < min_width_m:
        return _Region(basis, origin, np.zeros((0, 3, 2)), np.zeros((0, 2, 2)), outline)

    mesh = part.mesh
    tri = mesh.triangles
    offset = (tri - origin) @ n  # (f, 3) heights above the face plane
    flat = (mesh.face_normals @ n >= _COPLANAR_COS) & (np.abs(offset).max(axis=1) <= _COPLANAR_M)
    tri2 = (tri[flat] - origin) @ basis[:2].T  # (t, 3, 2)
    return _Region(basis, origin, tri2, _true_boundary(tri2), outline)


def _true_boundary(tri2: NDArray[np.float64]) -> NDArray[np.float64]:
    """(s, 2, 2) edges of the triangle set with the region on one side only.

    Edges used by one triangle are candidates; one with coplanar triangles on
    both sides (a T-junction of a non-conforming triangulation) is dropped.
    """
    if len(tri2) == 0:
        return np.zeros((0, 2, 2))
    seg = np.stack([tri2, np.roll(tri2, -1, axis=1)], axis=2).reshape(-1, 2, 2)
    scale = max(float(np.ptp(tri2.reshape(-1, 2), axis=0).max()), 1e-9)
    q = np.round(seg / (1e-7 * scale)).astype(np.int64)
    swap = (q[:, 0, 0] > q[:, 1, 0]) | ((q[:, 0, 0] == q[:, 1, 0]) & (q[:, 0, 1] > q[:, 1, 1]))
    q[swap] = q[swap][:, ::-1]
    _, inverse, counts = np.unique(
        q.reshape(-1, 4), axis=0, return_inverse=True, return_counts=True
    )
    once = seg[counts[inverse.ravel()] == 1]
    if len(once) == 0:
        return once
    d = once[:, 1] - once[:, 0]
    length = np.linalg.norm(d, axis=1, keepdims=True)
    side = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-300)
    eps = 1e-6 * scale
    inner = np.ones(len(once), dtype=bool)
    for t in (0.25, 0.5, 0.75):
        mid = once[:, 0] + t * d
        inner &= _in_triangles(mid + eps * side, tri2) & _in_triangles(mid - eps * side, tri2)
    return once[~inner]


def _grid(region: _Region, inset: float, extra: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m, 2) candidate points over the face: a grid over the outline's box, and ``extra``.

    The grid is not inset from the box: the outline need not be the flat
    region's edge (a T-junction splits one flat region into two faces).
    """
    lo, hi = region.outline.min(axis=0), region.outline.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    step = max(0.5 * inset, float(half.max()) / 12.0, 1e-4)
    # Symmetric about the box centre, so the centre lines of a strip are always sampled.
    axes = [mid[k] + step * np.arange(-(half[k] // step), half[k] // step + 1) for k in range(2)]
    gu, gv = np.meshgrid(*axes, indexing="ij")
    return np.vstack([np.stack([gu.ravel(), gv.ravel()], axis=1), extra])


def _region_clearance(region: _Region, uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m,) distance from each point to the face's boundary; -1 outside the face."""
    inside = _in_triangles(uv, region.triangles) & _in_polygon(uv, region.outline)
    dist = _segment_distance(uv, region.boundary).min(axis=1, initial=np.inf)
    return np.where(inside, dist, -1.0)


def _tool_at(part: Part, region: _Region, uv: NDArray[np.float64], check: _Check) -> tuple:
    """The tool standing on the face at ``uv``, at the part's pose: (cylinder, its pose,
    a probe point just off the disc centre). Whether it comes near the floor, and its
    box, are ``_tool_boxes``'.

    The tool is a cylinder of the cup's radius from the face out along the
    normal, ``tool_length_m`` long.
    """
    r, length, gap = check.radius, check.tool_length_m, check.clearance_m
    n = region.basis[2]
    # Cylinder frame: z along the outward normal, centred half a tool length out.
    T_part_cyl = np.eye(4)
    T_part_cyl[:3, :3] = np.column_stack([region.basis[0], region.basis[1], n])
    T_part_cyl[:3, 3] = region.to_part(uv) + 0.5 * length * n
    T_world_cyl = part.T_world_part @ T_part_cyl
    axis = T_world_cyl[:3, 2]
    # A point just off the disc centre inside another part: the disc lies buried in it
    # (a BVH distance sees surfaces only, and a thick enough solid may hold the whole tool).
    probe = (T_world_cyl[:3, 3] - (0.5 * length - gap) * axis)[None]
    return coal.Cylinder(r, length), transform3s(T_world_cyl), probe


def _tool_boxes(
    part: Part, region: _Region, uv: NDArray[np.float64], check: _Check
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """For every point (m, 2) of a face: whether ``_tool_at``'s tool there comes nearer
    the floor than the clearance (m,), and its box's low and high corners grown by the
    clearance (m, 3) each (the same numbers as ``_tool_at``, for all points at once)."""
    r, length, gap = check.radius, check.tool_length_m, check.clearance_m
    n = region.basis[2]
    R_world = part.T_world_part[:3, :3]
    centres = (region.to_part(uv) + 0.5 * length * n) @ R_world.T + part.T_world_part[:3, 3]
    axis = R_world @ n
    ends = centres[:, None, :] + np.array([-0.5 * length, 0.5 * length])[None, :, None] * axis
    lowest = ends[:, :, 2].min(axis=1) - r * np.sqrt(max(0.0, 1.0 - axis[2] ** 2))
    return lowest < gap, ends.min(axis=1) - r - gap, ends.max(axis=1) + r + gap


class _ToolHits:
    """What blocks the tool standing on face ``lay`` at each of its points: part names,
    the floor, the part itself (``_tool_at``'s tool must keep ``clearance_m`` from
    them). Each pair is decided once per plan (kept in ``lay``)."""

    def __init__(self, part: Part, lay: _FaceLayout, check: _Check, obstacles: _Obstacles):
        assert lay.region is not None
        self.part, self.lay, self.check, self.obstacles = part, lay, check, obstacles
        length, gap = check.tool_length_m, check.clearance_m
        boxes = lay.boxes.get((length, gap))
        if boxes is None:
            boxes = lay.boxes[(length, gap)] = _tool_boxes(part, lay.region, lay.uv, check)
        self.on_floor, lo, hi = boxes
        b = obstacles.bounds
        self.near = np.all(
            (b[None, :, 0] <= hi[:, None]) & (b[None, :, 1] >= lo[:, None]), axis=2
        )  # (m, obstacles)
        m = len(lay.uv)
        self.rows = [
            lay.hit.setdefault((length, gap, weakref.ref(p)), np.full(m, -1, dtype=np.int8))
            for p in obstacles.parts
        ]
        self.itself = lay.hit.setdefault((length, gap, None), np.full(m, -1, dtype=np.int8))
        # The part lies within ``gap`` of the face's plane or behind it (the face is on its
        # hull): ``_meets_itself``'s tool, lifted two clearances off the plane, stays more
        # than ``gap`` away from it at every point.
        region = lay.region
        height = float(((part.mesh.vertices - region.origin) @ region.basis[2]).max())
        self.beyond_itself = height <= gap

    def blockers(self, i: int) -> set[str]:
        """What blocks the tool at point ``i`` (empty: it is free there)."""
        if self.on_floor[i]:
            return {"the floor"}
        lay, check, obstacles = self.lay, self.check, self.obstacles
        hits: set[str] = set()
        tool = None
        for k, near in enumerate(self.near[i].tolist()):
            if not near:
                continue
            row = self.rows[k]
            if row[i] < 0:
                if tool is None:
                    tool = self._tool(i)
                cyl, tf, probe = tool
                buried = winding_numbers(probe - obstacles.poses_np[k], obstacles.triangles[k])[0]
                row[i] = bool(buried > 0.5) or coal.distance(
                    obstacles.models[k], obstacles.poses[k], cyl, tf,
                    coal.DistanceRequest(), coal.DistanceResult(),
                ) < check.clearance_m  # fmt: skip
            if row[i]:
                hits.add(repr(obstacles.names[k]))
        if self.itself[i] < 0:
            assert lay.region is not None
            self.itself[i] = not self.beyond_itself and _meets_itself(
                lay.region, lay.uv[i], check, obstacles
            )
        if self.itself[i]:
            hits.add("the part itself")
        return hits

    def _tool(self, i: int) -> tuple:
        lay, length, gap = self.lay, self.check.tool_length_m, self.check.clearance_m
        tool = lay.tools.get((i, length, gap))
        if tool is None:
            assert lay.region is not None
            tool = lay.tools[(i, length, gap)] = _tool_at(
                self.part, lay.region, lay.uv[i], self.check
            )
        return tool


def _meets_itself(
    region: _Region, uv: NDArray[np.float64], check: _Check, obstacles: _Obstacles
) -> bool:
    """Whether the tool on the face at ``uv`` meets the part itself (an L, a recess):
    the tool's cylinder lifted 2 clearances off the face, in the part's frame."""
    r, length, gap = check.radius, check.tool_length_m, check.clearance_m
    n = region.basis[2]
    lift = 2.0 * gap + 1e-4
    T_self = np.eye(4)
    T_self[:3, :3] = np.column_stack([region.basis[0], region.basis[1], n])
    T_self[:3, 3] = region.to_part(uv) + (lift + 0.5 * (length - lift)) * n
    short = coal.Cylinder(r, max(length - lift, 1e-4))
    d = coal.distance(
        obstacles.self_model,
        coal.Transform3s(),
        short,
        transform3s(T_self),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    return bool(d < gap)


def _tcp_poses(
    basis: NDArray[np.float64], point: NDArray[np.float64], spins: int
) -> NDArray[np.float64]:
    """(spins, 4, 4) T_part_tcp at ``point``: z = inward normal, x = the face's u axis
    turned by 2 pi k / spins about it."""
    u, v, n = basis
    # y = z x x is linear in x = cos u + sin v: with z = -n, (-n) x u = -v and (-n) x v = u.
    angle = 2.0 * np.pi * np.arange(spins) / spins
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    T = np.zeros((spins, 4, 4))
    T[:, :3, 0] = c * u + s * v
    T[:, :3, 1] = s * u - c * v
    T[:, :3, 2] = -n
    T[:, :3, 3], T[:, 3, 3] = point, 1.0
    return T


def _spread(
    uv: NDArray[np.float64], score: NDArray[np.float64], min_gap: float, k: int
) -> list[int]:
    """Up to ``k`` indices of the best points, each ``min_gap`` from those taken before."""
    taken: list[int] = []
    for i in np.argsort(-score, kind="stable"):
        if all(np.linalg.norm(uv[i] - uv[j]) >= min_gap for j in taken):
            taken.append(int(i))
            if len(taken) == k:
                break
    return taken


def _in_triangles(p: NDArray[np.float64], tri: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(m,) whether each (m, 2) point lies in any of the (t, 3, 2) triangles."""
    if len(tri) == 0:
        return np.zeros(len(p), dtype=bool)
    out = np.zeros(len(p), dtype=bool)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    area = _cross(b - a, c - a)
    sign = np.where(area >= 0.0, 1.0, -1.0)
    eps = -1e-12 * np.abs(area)
    for lo in range(0, len(p), 2048):
        q = p[lo : lo + 2048, None, :]
        w0 = sign * _cross(b - a, q - a)
        w1 = sign * _cross(c - b, q - b)
        w2 = sign * _cross(a - c, q - c)
        out[lo : lo + 2048] = ((w0 >= eps) & (w1 >= eps) & (w2 >= eps)).any(axis=1)
    return out


def _in_polygon(p: NDArray[np.float64], poly: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(m,) even-odd test of (m, 2) points against the closed (k, 2) polygon."""
    a, b = poly, np.roll(poly, -1, axis=0)
    px, py = p[:, None, 0], p[:, None, 1]
    crosses = (a[:, 1] > py) != (b[:, 1] > py)
    dy = np.where(b[:, 1] == a[:, 1], 1e-300, b[:, 1] - a[:, 1])
    x_at = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / dy
    return np.asarray((crosses & (px < x_at)).sum(axis=1) % 2 == 1)


def _segment_distance(p: NDArray[np.float64], seg: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m, s) distances from (m, 2) points to (s, 2, 2) segments."""
    a, d = seg[:, 0], seg[:, 1] - seg[:, 0]
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    rel = p[:, None, :] - a[None]
    t = np.clip((rel * d[None]).sum(axis=2) / dd, 0.0, 1.0)
    return np.linalg.norm(rel - t[..., None] * d[None], axis=2)


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _size_mm(part: Part, index: int) -> str:
    a, b = sorted(_region(part, part.planar_faces[index], np.inf).extents * 1e3)
    return f"{a:.0f} × {b:.0f} mm"


def _axis_name(n: NDArray[np.float64]) -> str:
    k = int(np.argmax(np.abs(n)))
    if abs(n[k]) > 0.999:
        return ("+" if n[k] > 0 else "-") + "xyz"[k]
    return "(" + ", ".join(f"{x:.2f}" for x in n) + ")"
