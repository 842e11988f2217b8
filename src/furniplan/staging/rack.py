"""Staging racks: two low walls that keep a part standing that the floor alone cannot.

A part that a tool picks from the floor only where it would balance (a chair's U
frame on its two rod ends tips at 1.4°, a rail on its edge under 2°: ``resting.
NeedsFixture``) is thin across one horizontal direction and wide along the other.
Two walls parallel to its long side, ``GAP_M`` clear of it on each side, catch it
across: tilted towards a wall it leans on it after ``lean_deg`` (asin of the gap over
the wall's height) and stays there. Along the walls nothing helps: the part must
still tilt ``min_tip_deg`` about an axis square to them before it falls, over the
ends of what it stands on. The tool, jaws open round the part, stays
``clearance_m`` above the walls' tops, so picking it up never meets them; and the
part's own sides rise past the walls' tops where the walls stand, so it leans on
the walls, not over them.

A rack is described in the rest frame: the part turned by the rest's rotation, the
floor at z = 0, the origin on the floor beneath the part's centre of mass (its body
frame's origin). ``rack_obstacles`` puts its walls in the world as the cell's
fixed boxes, for the arms' collision checks and MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from furniplan.geometry.id_memo import IdMemo
from furniplan.geometry.part import Part
from furniplan.grasps.grasp import Grasp
from furniplan.robot.tool import Tool
from furniplan.robot.workcell import Obstacle
from furniplan.staging.resting import (
    LOW_MARGIN_M,
    SUPPORT_TOL_M,
    candidate_rests,
    rest_tip_deg,
    tip_angle_deg,
    tool_points_part,
)

GAP_M = 0.002  # between the part and each wall: it goes in and comes out untouched
WALL_M = 0.010  # a wall's thickness
MAX_LEAN_DEG = 1.5  # the part leans on a wall before it tilts this far
# The tallest wall: the lift (``tool_moves.PRE_GRASP_M``, 10 cm) takes the part clear
# of it by more than the coarse joint search's margin (``arm_motion.COARSE_MARGIN_M``).
MAX_WALL_M = 0.08
_REACH_TOL_M = 1.0e-3  # the part's side at the walls' top lies this close to its widest
# rack_rest's answers, by the part's mesh, the tool and the grasp.
_RESTS: IdMemo[tuple[tuple[NDArray[np.float64], Rack] | str]] = IdMemo(4096)


@dataclass(frozen=True)
class Rack:
    """Two walls keeping a staged part upright, in the rest frame (see module).

    R: (3, 3) the rest's rotation of the part frame.
    along: (2,) unit, horizontal: the walls' direction (the part's long side).
    walls: per wall (T_rest_wall (4, 4), half extents (3,) metres along the wall's
        axes: along the walls, across them, up).
    height_m: the walls' height; lean_deg: how far the part tilts across before
        it leans on a wall; tip_deg: how far along the walls it tilts before it
        falls.
    """

    R: NDArray[np.float64]
    along: NDArray[np.float64]
    walls: tuple[tuple[NDArray[np.float64], NDArray[np.float64]], ...]
    height_m: float
    lean_deg: float
    tip_deg: float


def rack_rest(
    part: Part, grasp: Grasp, tool: Tool, min_tip_deg: float, clearance_m: float
) -> tuple[NDArray[np.float64], Rack] | str:
    """The rest (its (3, 3) rotation) in which ``part`` waits in a rack for ``tool``'s
    ``grasp``, and the rack; or why none. Of the rests whose centre of mass lies over
    what they stand on and that leave the tool ``clearance_m`` above the floor (as
    ``resting.tool_resting_rotation`` asks of a rest on the bare floor), the one whose
    approach is least tilted, then steadiest along its walls. Remembered: the grasp
    table, the reach test and each attempt's staging ask again of the same grasp."""
    pose = grasp.T_part_tcp.tobytes()
    key = (id(part.mesh), id(tool), pose, grasp.width_m, min_tip_deg, clearance_m)
    known = _RESTS.get(key, (part.mesh, tool))
    if known is None:
        known = (_rack_rest(part, grasp, tool, min_tip_deg, clearance_m),)
        _RESTS.put(key, (part.mesh, tool), known)
    return known[0]


def _rack_rest(
    part: Part, grasp: Grasp, tool: Tool, min_tip_deg: float, clearance_m: float
) -> tuple[NDArray[np.float64], Rack] | str:
    points = tool_points_part(tool, grasp)
    found: list[tuple[float, float, NDArray[np.float64], Rack]] = []
    first = ""
    for r in candidate_rests(part, grasp, tool, LOW_MARGIN_M, min_tip_deg):
        if r.room_m < clearance_m or r.inside_m < LOW_MARGIN_M:
            continue
        rack = rack_for(part, r.R, points, min_tip_deg, clearance_m)
        if isinstance(rack, str):
            first = first or rack
            continue
        found.append((round(r.tilt_deg, 6), -rack.tip_deg, r.R, rack))
    if not found:
        return first or "no rest stands over its support with the tool clear of the floor"
    _, _, R, rack = min(found, key=lambda f: (f[0], f[1]))
    return R, rack


def staged_rack(
    part: Part,
    R: NDArray[np.float64],
    grasp: Grasp,
    tool: Tool,
    tolerances: tuple[float, float],
) -> Rack | None:
    """The rack ``part`` needs, staged turned by ``R`` (3, 3, a turn about z allowed
    after the rest's rotation) for ``tool``'s ``grasp``: None when it stands on the
    bare floor (or no rack holds it there). tolerances: (least tipping angle, degrees;
    the tool's clearance, metres)."""
    min_tip_deg, clearance_m = tolerances
    if rest_tip_deg(part, R) >= min_tip_deg:
        return None
    rack = rack_for(part, R, tool_points_part(tool, grasp), min_tip_deg, clearance_m)
    return None if isinstance(rack, str) else rack


def rack_corners(rack: Rack) -> NDArray[np.float64]:
    """(8 k, 3) the corners of the rack's walls in the rest frame."""
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    return np.vstack([(signs * h) @ T[:3, :3].T + T[:3, 3] for T, h in rack.walls])


def rack_for(
    part: Part,
    R: NDArray[np.float64],
    tool_points: NDArray[np.float64],
    min_tip_deg: float,
    clearance_m: float,
) -> Rack | str:
    """The rack that keeps ``part``, turned by ``R`` (3, 3) onto the floor, standing
    while ``tool_points`` ((k, 3) the tool's bounding points, jaws open, part frame:
    ``resting.tool_points_part``) pick it; or why no rack does (see module)."""
    lying = part.mesh.vertices @ R.T
    floor = float(lying[:, 2].min())
    height = -floor  # the centre of mass above the floor
    low = lying[lying[:, 2] <= floor + SUPPORT_TOL_M, :2]
    across = _narrowest(lying[:, :2])
    along = np.array([across[1], -across[0]])  # along, across, up: right-handed
    ends = low @ along
    tip = tip_angle_deg(float(min(ends.max(), -ends.min())), height)
    if tip < min_tip_deg:
        return (
            f"in a rack it would still tip along the walls at {tip:.1f}° "
            f"(at least {min_tip_deg:.0f}° needed)"
        )
    wall_h = GAP_M / math.sin(math.radians(MAX_LEAN_DEG))
    tool_low = float((tool_points @ R.T)[:, 2].min()) - floor
    if wall_h + clearance_m > tool_low:
        return (
            f"its rack's walls, {wall_h * 1e3:.0f} mm tall, would stand in the way of the tool, "
            f"which comes down to {tool_low * 1e3:.0f} mm above the floor"
        )
    side = _sides_at(part, R, floor + wall_h, across)
    widest = lying[:, :2] @ across
    if (
        side is None
        or side[0] > widest.min() + _REACH_TOL_M
        or side[1] < widest.max() - _REACH_TOL_M
    ):
        return (
            f"its sides do not rise to its widest {wall_h * 1e3:.0f} mm above the floor, "
            "where a rack's walls would catch it"
        )
    lo, hi = float(widest.min()), float(widest.max())
    span = lying[:, :2] @ along
    half = np.array([0.5 * float(np.ptp(span)) + GAP_M, 0.5 * WALL_M, 0.5 * wall_h])
    mid = 0.5 * float(span.max() + span.min())
    walls = tuple(
        (_wall_pose(along, across, mid, offset, half[2]), half)
        for offset in (lo - GAP_M - 0.5 * WALL_M, hi + GAP_M + 0.5 * WALL_M)
    )
    lean = math.degrees(math.asin(GAP_M / wall_h))
    return Rack(np.asarray(R, dtype=float), along, walls, wall_h, lean, tip)


def rack_obstacles(
    rack: Rack, T_world_part: NDArray[np.float64], name: str
) -> tuple[Obstacle, ...]:
    """The rack's walls, as the cell's fixed boxes, for the part staged at
    ``T_world_part`` (4, 4) in it (its rotation a turn about z after ``rack.R``);
    named "``name`` wall 1" and "2"."""
    T_world_rest = np.eye(4)
    T_world_rest[:3, :3] = T_world_part[:3, :3] @ rack.R.T
    T_world_rest[:2, 3] = T_world_part[:2, 3]
    return tuple(
        Obstacle(f"{name} wall {k + 1}", T_world_rest @ T, h) for k, (T, h) in enumerate(rack.walls)
    )


def _wall_pose(
    along: NDArray[np.float64],
    across: NDArray[np.float64],
    mid: float,
    offset: float,
    half_h: float,
) -> NDArray[np.float64]:
    """(4, 4) a wall's pose in the rest frame: its x along the walls, its centre
    ``offset`` across from the centre of mass, standing on the floor."""
    T = np.eye(4)
    T[:2, 0], T[:2, 1] = along, across
    T[:2, 3] = mid * along + offset * across
    T[2, 3] = half_h
    return T


def _narrowest(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2,) unit: the direction across which the (n, 2) points' hull is narrowest."""
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return np.array([0.0, 1.0])
    normals = hull.equations[:, :2]
    widths = np.ptp(points[hull.vertices] @ normals.T, axis=0)
    return np.asarray(normals[int(np.argmin(widths))], dtype=float)


def _sides_at(
    part: Part, R: NDArray[np.float64], z: float, across: NDArray[np.float64]
) -> tuple[float, float] | None:
    """The part's extent across (``across``) where it is cut at height ``z`` of the
    rest (part frame turned by ``R``); None when nothing is there."""
    normal = R.T @ np.array([0.0, 0.0, 1.0])
    section = part.mesh.section(plane_origin=normal * z, plane_normal=normal)
    if section is None:
        return None
    pts = np.asarray(section.vertices, dtype=float) @ R.T
    w = pts[:, :2] @ across
    return float(w.min()), float(w.max())
