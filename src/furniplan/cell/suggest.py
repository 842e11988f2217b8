"""Base poses for furniture out of reach (``furniplan cell suggest``): a grid search
over cells of two arms of one model on the floor, facing each other across the
assembly, as the paper's.

The arms stand at (+d, 0, h) and (-d, 0, h), facing the work centre, for every
distance d of ``DISTANCES_M`` and pedestal height h of ``HEIGHTS_M``, each base at
least its pedestal's radius and ``BASE_CLEARANCE_M`` outside the assembly's
footprint. A candidate is scored by the real inverse kinematics of ``robot/``
(``reach_models.reached``, within the maker's joint limits, the TCP of the default
suction cup) at two kinds of poses:

- **final poses**: a part counts when both arms reach one of its face poses
  (``reach_models.face_poses``: the TCP on the centre of one of its largest flat
  faces, pointing into it) at its final pose, as modelled;
- **staging spots**: the corners and edge midpoints of the footprint's bounding
  rectangle grown by ``STAGING_GAP_M``, the TCP pointing straight down as high as
  the thickest part lies flat; a spot counts once for each arm reaching it (a
  part waits beside the arm that places it).

The score is the parts both arms reach plus the spots each arm reaches; a
candidate **works** when both arms reach every part and each reaches a spot. Ties
go to the larger spare reach (the least, over the arms and the parts they reach,
of TCP reach less the distance from the shoulder to the part's nearest face
pose), then the shorter distance, then the lower pedestal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from furniplan.robot.arm import ARM_NAMES, arm_model
from furniplan.robot.reach_models import face_poses, reached
from furniplan.robot.workcell import Workcell, default_workcell, pedestal_radius_m

if TYPE_CHECKING:
    from furniplan.geometry.assembly import Assembly

DISTANCES_M = tuple(round(0.2 + 0.05 * k, 2) for k in range(37))  # 0.2 .. 2.0 m
HEIGHTS_M = (0.0, 0.1, 0.25, 0.4, 0.6, 0.8)
BASE_CLEARANCE_M = 0.1
STAGING_GAP_M = 0.25


@dataclass(frozen=True, eq=False)
class Targets:
    """What the arms must reach. parts: the part names; part_poses: per part its face
    poses (k, 4, 4); spots: (m, 4, 4) the staging spots' TCP poses; footprint: (h, 2)
    the footprint's convex hull, seen from above (counter-clockwise)."""

    parts: tuple[str, ...]
    part_poses: tuple[NDArray[np.float64], ...]
    spots: NDArray[np.float64]
    footprint: NDArray[np.float64]


@dataclass(frozen=True)
class BaseScore:
    """One candidate: the bases at (+-distance_m, 0, height_m); parts: those both arms
    reach; spots: per arm the staging spots it reaches; spare_m: see the module."""

    distance_m: float
    height_m: float
    parts: int
    spots: tuple[int, ...]
    spare_m: float

    @property
    def score(self) -> int:
        return self.parts + sum(self.spots)


@dataclass(frozen=True)
class Suggestion:
    """The search for one model: its best candidates, best first (empty: no base pose
    stands clear of the footprint), how many parts and spots there are, and whether
    the best works."""

    model: str
    best: tuple[BaseScore, ...]
    parts: int
    spots: int

    @property
    def works(self) -> bool:
        return bool(self.best) and _works(self.best[0], self.parts)


def _works(s: BaseScore, parts: int) -> bool:
    return s.parts == parts and all(n > 0 for n in s.spots)


def targets_of(assembly: Assembly) -> Targets:
    """The final poses and staging spots of ``assembly`` (see the module)."""
    from scipy.spatial import ConvexHull

    poses = tuple(face_poses(p, p.T_world_part) for p in assembly.parts)
    points = np.vstack([p.world_mesh.vertices[:, :2] for p in assembly.parts])
    hull = points[ConvexHull(points).vertices]
    (x0, y0), (x1, y1) = hull.min(axis=0) - STAGING_GAP_M, hull.max(axis=0) + STAGING_GAP_M
    xs, ys = (x0, 0.5 * (x0 + x1), x1), (y0, 0.5 * (y0 + y1), y1)
    height = max(float(np.min(p.bounds[1] - p.bounds[0])) for p in assembly.parts)
    spots = []
    for x in xs:
        for y in ys:
            if x == xs[1] and y == ys[1]:
                continue  # the middle is the assembly's
            T = np.eye(4)
            T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # the TCP pointing down
            T[:3, 3] = (x, y, height)
            spots.append(T)
    return Targets(tuple(assembly.names), poses, np.array(spots), hull)


def candidate_cell(model: str, distance_m: float, height_m: float) -> Workcell:
    """The cell of one candidate: two ``model`` arms at (+-distance_m, 0, height_m) on
    the floor, facing the work centre."""
    bases = {"A": (distance_m, 0.0, height_m), "B": (-distance_m, 0.0, height_m)}
    return default_workcell(model, bases=bases)


def suggest_bases(
    targets: Targets, model: str, keep: int = 5, working_only: bool = False
) -> Suggestion:
    """The ``keep`` best candidates for two ``model`` arms (see the module); with
    ``working_only``, of those that might work (every part's face poses within both
    arms' reach spheres: a quick test before the inverse kinematics)."""
    clear = pedestal_radius_m(arm_model(model)) + BASE_CLEARANCE_M
    cells = [
        (candidate_cell(model, d, h), d, h)
        for d in DISTANCES_M
        if distance_outside(targets.footprint, np.array([d, 0.0])) > clear
        and distance_outside(targets.footprint, np.array([-d, 0.0])) > clear
        for h in HEIGHTS_M
    ]
    if working_only:
        cells = [c for c in cells if _in_spheres(targets, c[0])]
    scores = [_score(targets, cell, d, h) for cell, d, h in cells]
    scores.sort(key=lambda s: (-s.score, -s.spare_m, s.distance_m, s.height_m))
    return Suggestion(model, tuple(scores[:keep]), len(targets.parts), len(targets.spots))


def models_that_work(targets: Targets, skip: Sequence[str]) -> tuple[Suggestion, ...]:
    """The searches of the UR models (``ARM_NAMES`` order, but ``skip``) whose best
    candidate works."""
    found = (
        suggest_bases(targets, m, keep=1, working_only=True) for m in ARM_NAMES if m not in skip
    )
    return tuple(s for s in found if s.works)


def distance_outside(hull: NDArray[np.float64], point: NDArray[np.float64]) -> float:
    """How far ``point`` (2,) lies outside the convex polygon ``hull`` (h, 2),
    counter-clockwise; negative inside."""
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.c_[edges[:, 1], -edges[:, 0]] / np.linalg.norm(edges, axis=1)[:, None]
    signed = np.einsum("ij,ij->i", point - hull, normals)
    if signed.max() <= 0.0:
        return float(signed.max())
    # Outside: the distance to the nearest edge segment.
    t = np.clip(
        np.einsum("ij,ij->i", point - hull, edges) / np.einsum("ij,ij->i", edges, edges), 0, 1
    )
    return float(np.linalg.norm(hull + t[:, None] * edges - point, axis=1).min())


def _in_spheres(targets: Targets, cell: Workcell) -> bool:
    """Whether each part has a face pose within each arm's TCP reach of its shoulder."""
    for arm in cell.arm_names:
        shoulder, reach = cell.shoulder_centre(arm), cell.tcp_reach_of(arm)
        for poses in targets.part_poses:
            if not len(poses) or np.linalg.norm(poses[:, :3, 3] - shoulder, axis=1).min() > reach:
                return False
    return True


def _score(targets: Targets, cell: Workcell, distance_m: float, height_m: float) -> BaseScore:
    both = np.ones(len(targets.parts), dtype=bool)
    spots, spare = [], np.inf
    for arm in cell.arm_names:
        kin = cell.kinematics(arm)
        shoulder, reach = cell.shoulder_centre(arm), cell.tcp_reach_of(arm)
        for k, poses in enumerate(targets.part_poses):
            hit = reached(kin, poses) if len(poses) else np.zeros(0, dtype=bool)
            both[k] &= bool(hit.any())
            if hit.any():
                d = np.linalg.norm(poses[hit][:, :3, 3] - shoulder, axis=1).min()
                spare = min(spare, reach - float(d))
        spots.append(int(reached(kin, targets.spots).sum()))
    return BaseScore(distance_m, height_m, int(both.sum()), tuple(spots), float(spare))


def suggested_cell_dict(model: str, best: BaseScore) -> dict[str, Any]:
    """The cell file object (``data/cell.schema.json``) of candidate ``best``."""
    arms = {
        a: {"model": model, "base": [x, 0.0, best.height_m], "pedestal_m": best.height_m}
        for a, x in (("A", best.distance_m), ("B", -best.distance_m))
    }
    return {
        "format": "furniplan-cell",
        "format_version": "1.0",
        "name": f"{model}-suggested",
        "arms": arms,
        "surface": {"kind": "floor"},
    }
