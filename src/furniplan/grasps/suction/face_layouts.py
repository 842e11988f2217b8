"""Each planar face's suction candidate points, scored and ordered, before any
other part is looked at (they depend only on the part, the cup and which way is
out of the assembly).

Ranking (higher is better): near the projection of the part's centroid onto
the face (small lever arm, low torque on the cup), far from the face's edges,
on a large face; and, more weakly, on a face turned away from the assembly's
centroid and upwards at the final pose, where the arms (above the floor,
outside the assembly) reach it from.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.part import Part
from furniplan.geometry.part_memo import per_part
from furniplan.grasps.suction.face_regions import (
    FaceRegion,
    face_region,
    region_clearance,
    region_grid,
)

# Score weights: lever arm (normalised by the part's size), edge distance
# (normalised by the cup radius, saturating at one radius), face area
# (normalised by the part's largest face).
W_LEVER = 1.0


W_EDGE = 0.5


W_AREA = 0.5


# Weaker preferences: outward normal away from the assembly centroid, and up.
W_OUT = 0.25


W_UP = 0.25


@dataclass(frozen=True, eq=False)
class FaceLayout:
    """One face's candidate points before any other part is looked at: they depend
    only on the part (its shape and pose), the cup and which way is out of the
    assembly, so they are worked out once per part and cup (``face_layouts``).

    uv: (m, 2) points where the disc fits; score: (m,); order: best first.
    hit: (tool length, clearance, obstacle) -> (m,) int8 whether the tool at each
        point meets the obstacle (1), does not (0), or not yet known (-1): another
        part (at its pose; a weak reference, so the layout keeps no other part
        alive), or None for the part itself; filled as points are tried, so each
        pair is checked once per plan.
    tools: (point index, tool length, clearance) -> ``tool_at``'s tool there.
    boxes: (tool length, clearance) -> ``tool_boxes`` of every point.
    near: radius -> the points sorted along u, their u, and the neighbours found
        (``neighbours``).
    candidates: (spins, point index) -> ``_point_candidates``; spins -> every
        point's cup centre and spun TCP poses.
    """

    index: int
    region: FaceRegion | None
    uv: NDArray[np.float64]
    score: NDArray[np.float64]
    order: NDArray[np.int64]
    hit: dict[tuple[float, float, weakref.ref[Part] | None], NDArray[np.int8]]
    tools: dict[tuple[int, float, float], tuple]
    boxes: dict[tuple[float, float], tuple[NDArray[np.bool_], NDArray, NDArray]]
    near: dict[float, tuple[NDArray[np.int64], NDArray[np.float64], dict]]
    candidates: dict[object, tuple]


def neighbours(lay: FaceLayout, r: float, i: int) -> NDArray[np.int64]:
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


@per_part
def face_layouts(
    part: Part, away: tuple[float, ...], r: float, inset: float, seed: int
) -> tuple[FaceLayout, ...]:
    """Each planar face's candidate points, scores and order (see ``FaceLayout``)."""
    rng = np.random.default_rng(seed)
    size = float(np.linalg.norm(np.ptp(part.mesh.vertices, axis=0)))
    max_area = max((f.area_m2 for f in part.planar_faces), default=1.0)
    none, out = np.zeros((0, 2)), []
    for index, face in enumerate(part.planar_faces):
        deadline.check(f"grasps of {part.name!r}: {index} of {len(part.planar_faces)} faces")
        region = None
        if face.area_m2 >= np.pi * inset**2:  # cheaper than the outline test below
            region = face_region(part, index, 2.0 * inset)
        if region is None or len(region.triangles) == 0:
            out.append(
                FaceLayout(
                    index, region, none, none[:, 0], none[:, 0].astype(int), {}, {}, {}, {}, {}
                )
            )
            continue
        # The centroid of the part (the part frame's origin) projected onto the face.
        c_uv = (-region.origin) @ region.basis[:2].T
        uv = region_grid(region, inset, np.array([c_uv, [0.0, 0.0]]))
        edge = region_clearance(region, uv)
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
        out.append(FaceLayout(index, region, uv, score, order, {}, {}, {}, {}, {}))
    return tuple(out)
