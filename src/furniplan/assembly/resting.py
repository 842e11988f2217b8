"""How a part lies on the floor waiting to be picked: stable, the tool's way in free.

A suction grasp points its face straight up (the cup comes down on it). Parallel
jaws need less and more: the grasp axis level (neither finger goes under the
part), the approach coming down from above, not necessarily straight, and
every finger shape above the floor with the jaws open round the part. So a
bar gripped across its width with a slanted approach lies on the flat side
nearest that approach, the approach tilted by the angle between them, rather
than balance on an edge to make the approach vertical.

The part frame's origin is its centre of mass (the volume centroid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from furniplan.errors import NoPlanPossible
from furniplan.geometry.part import Part
from furniplan.robot.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool

# Points this close to the lowest point carry the part (real meshes are not flat).
SUPPORT_TOL_M = 1.0e-3
# The grasp axis counts as level when it leans at most this (sine of 15°): a round rod's
# pairs lean a little; the fingers' height above the floor is checked on their corners.
_LEVEL_SIN = 0.26
_MAX_TILT_DEG = 60.0


def support_margin(points: NDArray[np.float64]) -> float:
    """Signed distance of the origin inside the convex hull of (n, 2) points (−inf if flat)."""
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return -math.inf
    # Hull equations: a·x + b·y + c <= 0 inside, with (a, b) unit.
    return float(-hull.equations[:, 2].max())


def rotation_between(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) the smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-12:
        # Opposite: half a turn about any axis perpendicular to a.
        axis = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(a, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def support_of(part: Part, R: NDArray[np.float64]) -> float:
    """How far (metres) the centre of mass lies inside the support of the part turned
    by ``R`` onto the floor (negative outside, −inf on an edge or a corner)."""
    lying = part.mesh.vertices @ R.T
    low = lying[lying[:, 2] <= lying[:, 2].min() + SUPPORT_TOL_M, :2]
    return support_margin(low)


def instability(inside: float, margin_m: float) -> str:
    """Why a part whose centre of mass lies ``inside`` its support is not stable."""
    need = f"at least {margin_m * 1e3:.0f} mm inside is needed"
    if inside == -math.inf:
        return "it would balance on an edge or a corner"
    if inside < 0:
        return f"its centre of mass is {-inside * 1e3:.0f} mm outside its support ({need})"
    return f"its centre of mass is only {inside * 1e3:.1f} mm inside its support ({need})"


@dataclass(frozen=True)
class _Rest:
    R: NDArray[np.float64]
    tilt_deg: float
    inside_m: float
    room_m: float  # lowest tool point above the floor
    cost: float  # the approach's tilt less the angle the part tips before it falls (degrees)


def jaw_resting_rotation(
    part: Part,
    grasp: Grasp,
    tool: ParallelJawTool,
    *,
    margin_m: float = 0.005,
    clearance_m: float = 0.003,
) -> NDArray[np.float64]:
    """(3, 3) rotation of the part frame laying ``part`` on the floor for the jaws'
    ``grasp`` (see module): stable by ``margin_m``, the grasp axis level, the
    approach at most 60° from straight down, every tool shape with the jaws open
    round the part ``clearance_m`` above the floor. Of those, the one whose
    approach is least tilted for how far the part tips before it falls;
    raises ``NoPlanPossible`` with the numbers of the best one tried when none.
    """
    T = grasp.T_part_tcp
    x, z = T[:3, 0] / np.linalg.norm(T[:3, 0]), T[:3, 2] / np.linalg.norm(T[:3, 2])
    corners = _tool_corners_part(tool, grasp)
    down = np.array([0.0, 0.0, -1.0])
    normals = [z]  # the approach itself straight down first
    steep = math.cos(math.radians(_MAX_TILT_DEG))
    for n in np.unique(np.round(part.mesh.convex_hull.face_normals, 6), axis=0):
        n = n / np.linalg.norm(n)
        if abs(float(n @ x)) <= _LEVEL_SIN and float(n @ z) >= steep:
            normals.append(n)
    rests = []
    for n in normals:
        R = rotation_between(n, down)
        tilt = math.degrees(math.acos(float(np.clip(-(R @ z)[2], -1.0, 1.0))))
        floor = float((part.mesh.vertices @ R.T)[:, 2].min())
        room = float((corners @ R.T)[:, 2].min()) - floor
        inside = support_of(part, R)
        # How far it tips before it falls: a bar stood on its end is barely stable.
        tip = math.degrees(math.atan2(inside, max(-floor, 1e-9))) if inside > 0 else 0.0
        rests.append(_Rest(R, tilt, inside, room, tilt - tip))
    rests.sort(key=lambda r: r.cost)
    for r in rests:
        if r.inside_m >= margin_m and r.room_m >= clearance_m:
            return r.R
    # Say why: the straight-down rest, and the best of the tilted ones.
    first = min(rests, key=lambda r: r.tilt_deg)
    parts = [f"with its jaws' approach pointing down: {_why(first, margin_m, clearance_m)}"]
    tilted = [r for r in rests if r is not first and r.tilt_deg > 1e-3]
    if tilted:
        best = max(tilted, key=lambda r: min(r.inside_m - margin_m, r.room_m - clearance_m))
        parts.append(
            f"nor on any of its {len(tilted)} flat sides that keep the grasp axis level with "
            f"the approach within {_MAX_TILT_DEG:.0f}° of vertical (best, tilted "
            f"{best.tilt_deg:.0f}°: {_why(best, margin_m, clearance_m)})"
        )
    else:
        parts.append(
            "and it has no flat side that keeps the grasp axis level with the approach within "
            f"{_MAX_TILT_DEG:.0f}° of vertical"
        )
    raise NoPlanPossible(
        f"cannot stage part {part.name!r} lying on the floor {'; '.join(parts)}; a grasp "
        "whose axis lies along a flat side may stage"
    )


def _why(r: _Rest, margin_m: float, clearance_m: float) -> str:
    if r.inside_m < margin_m:
        return instability(r.inside_m, margin_m)
    if r.room_m < 0:
        return (
            f"the open fingers would reach {-r.room_m * 1e3:.0f} mm into the floor "
            f"({clearance_m * 1e3:.0f} mm above it needed)"
        )
    return (
        f"the open fingers clear the floor by only {r.room_m * 1e3:.1f} mm "
        f"({clearance_m * 1e3:.0f} mm needed)"
    )


def _tool_corners_part(tool: ParallelJawTool, grasp: Grasp) -> NDArray[np.float64]:
    """(8k, 3) corners of the tool's boxes, jaws open round the part, in the part frame."""
    opened = tool.with_opening(tool.approach_width_m(grasp.width_m))
    T_part_flange = grasp.T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    out = []
    for shape in opened.collision_shapes():
        local = signs * np.asarray(shape.half_extents_m, dtype=float)
        T = T_part_flange @ shape.T_flange_shape
        out.append(local @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)
