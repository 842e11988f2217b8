"""Suction grasps: where a vacuum cup can hold a part, ranked best first.

A grasp point is a point of one of the part's planar faces where the whole cup
disc lies on that flat region (holes and notches included, with a margin) and
where the tool fits at the final pose: a cylinder of the cup's radius along the
outward normal, as long as the tool, is free of the other parts, of the floor
and of the part itself. The tool's z axis points into the part along the
inward normal; the spin about it is sampled.

The points and their ranking are ``face_layouts.py``'s (over the faces'
regions, ``face_regions.py``), whether the tool fits is ``tool_fit.py``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.geometry.touching import Touching
from furniplan.grasps.grasp import Grasp, GraspCandidate
from furniplan.grasps.grasp_options import CupSpots, Friction, GraspOptions
from furniplan.grasps.suction.face_layouts import FaceLayout, face_layouts, neighbours
from furniplan.grasps.suction.face_regions import FaceRegion, face_region, widest_disc_m
from furniplan.grasps.suction.tool_fit import TOOL_CLEARANCE_M, ToolCheck, ToolHits, ToolObstacles
from furniplan.robot.tool import VacuumTool


@dataclass(frozen=True, eq=False)
class _FaceReport:
    """What one face offers: where the cup fits, how good each point is, what blocks it.

    uv: (m, 2) points where the disc fits on the face; score: (m,) their scores;
    free: (m,) the tool was found free there; blockers: what blocked the others.
    """

    index: int
    region: FaceRegion | None
    uv: NDArray[np.float64]
    score: NDArray[np.float64]
    free: NDArray[np.bool_]
    blockers: frozenset[str]
    layout: FaceLayout | None = None

    @staticmethod
    def empty(index: int, region: FaceRegion | None = None) -> _FaceReport:
        none = np.zeros(0)
        return _FaceReport(index, region, np.zeros((0, 2)), none, none.astype(bool), frozenset())


# The shipped cup (``VacuumTool``'s defaults), with the default margin and clearance.
DEFAULT_CHECK = ToolCheck.of(VacuumTool())


def grasp_candidates(
    part: Part,
    assembly: Assembly,
    check: ToolCheck = DEFAULT_CHECK,
    *,
    present: tuple[str, ...] | None = None,
    seed: int = 0,
    spots: CupSpots = CupSpots(),  # noqa: B008 - frozen, safe as a default
) -> tuple[GraspCandidate, ...]:
    """Suction grasps of ``part`` at its final pose in ``assembly``, best first.

    part: the part to grasp; assembly: all parts at their final poses.
    check: the cup and tool: the disc must lie on the flat face at least
        ``check.margin_m`` from its edges and holes, and a cylinder of the cup's
        radius, as long as the tool, along the outward normal, must stay
        ``check.clearance_m`` away from the other parts and the floor.
    present: only these other parts are obstacles (default: all of them). The
        tool must be free of the parts present while the arm holds the part.
    seed: breaks ties between equally good points, repeatably.
    spots: how many points per face and spins per point are tried.

    Returns at most ``spots.points_per_face * spots.spins`` candidates per face; ()
    when the cup fits on no exposed face (``explain_no_grasp`` says why).
    """
    reports = _face_reports(part, assembly, check, present, spots.points_per_face, seed)
    out: list[GraspCandidate] = []
    for rep in reports:
        free = np.flatnonzero(rep.free)
        if not len(free):
            continue
        assert rep.layout is not None
        out += (c for i in free.tolist() for c in _point_candidates(rep.layout, i, spots.spins))
    out.sort(key=lambda c: -c.score)
    return tuple(out)


def _point_candidates(lay: FaceLayout, i: int, spins: int) -> tuple[GraspCandidate, ...]:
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
    *,
    probe_diameter_m: float = 0.01,
    tool_length_m: float = VacuumTool().length_m,
    clearance_m: float = TOOL_CLEARANCE_M,
    present: tuple[str, ...] | None = None,
) -> tuple[int, ...]:
    """Indices into ``part.planar_faces`` of the faces a tool can reach at the final pose.

    A face is exposed when some disc of ``probe_diameter_m`` on it has a free
    straight way out along its normal (``tool_length_m`` long, ``clearance_m``
    from the other parts and the floor). Faces lying on the floor or against a
    neighbour, and faces too small for the probe, are not exposed.
    """
    check = ToolCheck(probe_diameter_m, tool_length_m, 0.0, clearance_m)
    reports = _face_reports(part, assembly, check, present, 1, 0)
    return tuple(r.index for r in reports if r.free.any())


def explain_no_grasp(
    part: Part,
    assembly: Assembly,
    check: ToolCheck = DEFAULT_CHECK,
    *,
    contacts: Touching | None = None,
    present: tuple[str, ...] | None = None,
) -> str:
    """Why ``grasp_candidates`` (same options) finds nothing for ``part``; "" when it
    finds one. contacts: the contact graph, to name the parts it touches."""
    return explain_no_grasp_proof(part, assembly, check, contacts=contacts, present=present)[0]


def explain_no_grasp_proof(
    part: Part,
    assembly: Assembly,
    check: ToolCheck = DEFAULT_CHECK,
    *,
    contacts: Touching | None = None,
    present: tuple[str, ...] | None = None,
) -> tuple[str, bool]:
    """``explain_no_grasp``'s reason, and whether it is a fact of the faces' shapes
    (no flat face, none wide enough for the cup) rather than of the places sampled
    on them (every sampled place covered)."""
    label = f"part {part.name!r}"
    cup = f"{check.cup_diameter_m * 1e3:.0f} mm suction cup"
    if not part.planar_faces:
        return f"{label} has no flat face for the {cup}", True
    reports = _face_reports(part, assembly, check, present, 1, 0)
    if any(r.free.any() for r in reports):
        return "", False
    fitting = [r for r in reports if len(r.uv)]
    if not fitting:
        exposed = set(
            exposed_faces(
                part,
                assembly,
                tool_length_m=check.tool_length_m,
                clearance_m=check.clearance_m,
                present=present,
            )
        )
        pool = [r for r in reports if r.index in exposed] or reports
        best = max(pool, key=lambda r: part.planar_faces[r.index].area_m2)
        which = "exposed flat face" if best.index in exposed else "flat face"
        widest = widest_disc_m(face_region(part, best.index, 0.0))
        disc_mm = (check.cup_diameter_m + 2 * check.margin_m) * 1e3
        return (
            f"{label}: largest {which} {_size_mm(part, best.index)} is too narrow for the "
            f"{cup}, which needs a {disc_mm:.0f} mm flat disc "
            f"free of edges and holes (the widest on it is {widest * 1e3:.0f} mm; a smaller "
            "cup, `--cup MM`, may fit)"
        ), True
    faces = "; ".join(
        f"face {r.index} ({_size_mm(part, r.index)}, "
        f"normal {_axis_name(part.T_world_part[:3, :3] @ part.planar_faces[r.index].normal)}) "
        f"by {', '.join(sorted(r.blockers))}"
        for r in fitting
    )
    touching = sorted(contacts.neighbours(part.name)) if contacts is not None else []
    touch = f"; it touches {', '.join(repr(t) for t in touching)}" if touching else ""
    return (
        f"{label}: every flat face wide enough for the {cup} is covered at the final pose "
        f"(tool {check.tool_length_m * 1e3:.0f} mm long, {check.clearance_m * 1e3:.0f} mm "
        "clearance): "
        f"{faces}{touch}"
    ), False


def _face_reports(
    part: Part,
    assembly: Assembly,
    check: ToolCheck,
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
    layouts = face_layouts(part, tuple(float(a) for a in away), r, r + check.margin_m, seed)
    obstacles: ToolObstacles | None = None
    reports: list[_FaceReport] = []
    for lay in layouts:
        uv = lay.uv
        if lay.region is None or not len(uv):
            reports.append(_FaceReport.empty(lay.index, lay.region))
            continue
        if obstacles is None:
            obstacles = ToolObstacles.build(part, assembly, present)
        free = np.zeros(len(uv), dtype=bool)
        # Within a cup radius of a point found free: skipped.
        covered = np.zeros(len(uv), dtype=bool)
        n_free = 0
        blockers: set[str] = set()
        tool_hits = ToolHits(part, lay, check, obstacles)
        for i in lay.order.tolist():
            if covered[i]:
                continue
            deadline.check(f"grasps of {part.name!r}: tool clearance on face {lay.index}")
            hits = tool_hits.blockers(i)
            blockers |= hits
            if not hits:
                free[i] = True
                covered[neighbours(lay, r, i)] = True
                n_free += 1
                if n_free >= want:
                    break
        reports.append(
            _FaceReport(lay.index, lay.region, uv, lay.score, free, frozenset(blockers), lay)
        )
    return reports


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


def _size_mm(part: Part, index: int) -> str:
    a, b = sorted(face_region(part, index, np.inf).extents * 1e3)
    return f"{a:.0f} × {b:.0f} mm"


def _axis_name(n: NDArray[np.float64]) -> str:
    k = int(np.argmax(np.abs(n)))
    if abs(n[k]) > 0.999:
        return ("+" if n[k] > 0 else "-") + "xyz"[k]
    return "(" + ", ".join(f"{x:.2f}" for x in n) + ")"


@dataclass(frozen=True)
class CupSearch:
    """The vacuum cup's ``GraspSearch``: ``grasp_candidates`` and
    ``explain_no_grasp_proof`` for one cup and tool (``check``)."""

    check: ToolCheck

    def candidates(
        self, part: Part, assembly: Assembly, present: tuple[str, ...] | None, options: GraspOptions
    ) -> tuple[GraspCandidate, ...]:
        return grasp_candidates(part, assembly, self.check, present=present,
                                seed=options.seed, spots=options.spots)  # fmt: skip

    def why_none(
        self,
        part: Part,
        assembly: Assembly,
        present: tuple[str, ...] | None,
        contacts: Touching | None,
        friction: Friction,
    ) -> tuple[str, bool]:
        return explain_no_grasp_proof(
            part, assembly, self.check, contacts=contacts, present=present
        )
