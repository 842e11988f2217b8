"""How a part lies on the floor waiting to be picked: stable, the tool's way in free.

A suction grasp points its face straight up (the cup comes down on it) when the
part then lies stable; else the part lies on another flat side, the cup's
approach tilted square to its face. Parallel jaws need less and more: the grasp
axis level (neither finger goes under the part), the approach coming down from
above, not necessarily straight, and every finger shape above the floor with
the jaws open round the part. So a bar gripped across its width with a slanted
approach lies on the flat side nearest that approach, the approach tilted by
the angle between them, rather than balance on an edge to make the approach
vertical; and a rail with a ridged back lies on a slope of the ridge, its flat
face tilted up to the cup.

A part stands when it must be tilted at least ``min_tip_deg`` (``Tolerances.
staged_tip_rad``, 10°) before it falls: its tipping angle, atan(distance of the
centre of mass's projection inside the nearest support edge / height of the
centre of mass), counts the height that a margin alone ignores (a leg whose
centre of mass is 412 mm up, 5 mm inside its foot, tips at 0.7°; a strip whose
centre of mass is 5 mm up, 2 mm inside, at 22°). The centre of mass must also
lie ``LOW_MARGIN_M`` inside, for the mesh's noise. Of the rests that stand, those
``margin_m`` inside come first; among them the one whose approach is least tilted
for how far it tips, so a part lies flat with its centre of mass low, as it would
come to rest by itself. A grasp that can pick the part only from a pose that does
not stand is refused with the angle and the note that it needs a fixture or a
rack (``NeedsFixture``): never a balancing pose.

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
from furniplan.geometry.part_memo import per_part
from furniplan.grasps.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool, Tool

# Points this close to the lowest point carry the part (real meshes are not flat).
SUPPORT_TOL_M = 1.0e-3
# Least distance inside the support (meshes are not flat), and the default least
# tipping angle (``Tolerances.staged_tip_rad``).
LOW_MARGIN_M = 1.0e-3
MIN_TIP_DEG = 10.0
# The grasp axis counts as level when it leans at most this (sine of 15°): a round rod's
# pairs lean a little; the fingers' height above the floor is checked on their corners.
_LEVEL_SIN = 0.26
_MAX_TILT_DEG = 60.0
_RIM_POINTS = 16  # points on each end circle of a cylindrical tool shape


def support_margin(points: NDArray[np.float64]) -> float:
    """Signed distance of the origin inside the convex hull of (n, 2) points (−inf if flat)."""
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return -math.inf
    # Hull equations: a·x + b·y + c <= 0 inside, with (a, b) unit.
    return float(-hull.equations[:, 2].max())


def rotation_between(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) the smallest rotation taking unit vector ``a`` to unit vector ``b``.

    Built from a unit axis and an angle, so it is a rotation to rounding even when
    ``a`` is nearly opposite ``b``: there the textbook ``I + K + K²/(1 + a·b)``
    divides by almost zero and scales two axes (by 3e-5 for a face 1e-6 rad off
    vertical), and the IK solver then rejects every pose made with it.
    """
    v = np.cross(a, b)
    s, c = float(np.linalg.norm(v)), float(a @ b)
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        # Opposite: half a turn about any axis perpendicular to a.
        axis = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(a, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    k = v / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    angle = math.atan2(s, c)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def support_of(part: Part, R: NDArray[np.float64]) -> float:
    """How far (metres) the centre of mass lies inside the support of the part turned
    by ``R`` onto the floor (negative outside, −inf on an edge or a corner)."""
    lying = part.mesh.vertices @ R.T
    low = lying[lying[:, 2] <= lying[:, 2].min() + SUPPORT_TOL_M, :2]
    return support_margin(low)


def tip_angle_deg(inside: float, height: float) -> float:
    """How far (degrees) a part whose centre of mass lies ``inside`` its support and
    ``height`` above the floor must be tilted before it falls (0 when not inside)."""
    return math.degrees(math.atan2(inside, max(height, 1e-9))) if inside > 0 else 0.0


def rest_tip_deg(part: Part, R: NDArray[np.float64]) -> float:
    """How far (degrees) ``part`` turned by ``R`` onto the floor must be tilted before
    it falls (0 when it does not stand)."""
    height = -float((part.mesh.vertices @ R.T)[:, 2].min())
    return tip_angle_deg(support_of(part, R), height)


def stability(inside: float, height: float, margin_m: float, min_tip_deg: float) -> int:
    """2: stands (tips past ``min_tip_deg``) well inside its support (``margin_m``);
    1: stands, less far inside; 0: does not stand (see module)."""
    if inside < LOW_MARGIN_M or tip_angle_deg(inside, height) < min_tip_deg:
        return 0
    return 2 if inside >= margin_m else 1


def instability(inside: float, height: float, min_tip_deg: float) -> str:
    """Why a part whose centre of mass lies ``inside`` its support, ``height`` above
    the floor, does not stand."""
    need = f"it must tilt at least {min_tip_deg:.0f}° before it falls"
    if inside == -math.inf:
        return f"it would balance on an edge or a corner ({need})"
    if inside < 0:
        return f"its centre of mass is {-inside * 1e3:.0f} mm outside its support ({need})"
    return (
        f"it tips at {tip_angle_deg(inside, height):.1f}°, its centre of mass "
        f"{height * 1e3:.0f} mm high and {inside * 1e3:.1f} mm inside its support ({need})"
    )


class NeedsFixture(NoPlanPossible):
    """The tool picks the part from the floor only from poses that do not stand:
    ``tip_deg`` the steadiest one's tipping angle. The part needs a fixture or a rack."""

    def __init__(self, reason: str, part: str, tip_deg: float) -> None:
        self.tip_deg = tip_deg
        super().__init__(reason, part=part)

    def __reduce__(self) -> tuple[type[NeedsFixture], tuple[str, str, float]]:
        return (NeedsFixture, (self.reason, self.part or "", self.tip_deg))


@dataclass(frozen=True)
class Rest:
    """A way the part may lie on the floor for a grasp (``candidate_rests``)."""

    R: NDArray[np.float64]
    tilt_deg: float
    inside_m: float
    height_m: float  # the centre of mass above the floor
    room_m: float  # lowest tool point above the floor
    cost: float  # the approach's tilt less the angle the part tips before it falls (degrees)
    stable: int  # ``stability``
    tip_deg: float  # how far it tilts before it falls


def tool_resting_rotation(
    part: Part,
    grasp: Grasp,
    tool: Tool,
    *,
    margin_m: float = 0.005,
    clearance_m: float = 0.003,
    min_tip_deg: float = MIN_TIP_DEG,
) -> NDArray[np.float64]:
    """(3, 3) rotation of the part frame laying ``part`` on the floor for ``tool``'s
    ``grasp`` (see module): standing (tilted ``min_tip_deg`` before it falls), the
    approach at most 60° from straight down (parallel jaws: the grasp axis level),
    every tool shape (jaws open round the part) ``clearance_m`` above the floor. A
    cup comes straight down when the part stands well inside its support so; else,
    of the rests that stand well inside their support, then of those less far
    inside, the one whose approach is least tilted for how far the part tips before
    it falls. Raises ``NoPlanPossible`` with the numbers of the best one tried when
    none (a fixture or a rack needed when none stands).
    """
    jaws = isinstance(tool, ParallelJawTool)
    rests = candidate_rests(part, grasp, tool, margin_m, min_tip_deg)
    # A cup straight down on a part lying well inside its support, as it always was.
    rests.sort(key=lambda r: (not jaws and r.tilt_deg > 1e-3, r.cost))
    for level in (2, 1):
        for r in rests:
            # A cup straight down stands on the part's top: only a tilted one nears the floor.
            clear = r.room_m >= clearance_m or (not jaws and r.tilt_deg <= 1e-3)
            if r.stable >= level and clear:
                return r.R
    text = _no_rest_text(part, grasp, jaws, rests, min_tip_deg, clearance_m)
    pickable = [r for r in rests if r.room_m >= clearance_m or (not jaws and r.tilt_deg <= 1e-3)]
    if pickable:
        # The tool picks it from some pose, but none stands: a balancing pose is no answer.
        steadiest = max(r.tip_deg for r in pickable)
        tool_name = "the open fingers" if jaws else "the cup"
        text += (
            f"; every pose {tool_name} can pick it from tips at under {min_tip_deg:.0f}° (at "
            f"best {steadiest:.1f}°): it needs a fixture or a rack to wait in"
        )
        raise NeedsFixture(text, part.name, steadiest)
    raise NoPlanPossible(text, part=part.name)


def candidate_rests(
    part: Part, grasp: Grasp, tool: Tool, margin_m: float, min_tip_deg: float
) -> list[Rest]:
    """The part's candidate rests for the grasp: the approach straight down, then each
    flat side (of its convex hull) within 60° of it (jaws: keeping the grasp axis level)."""
    T = grasp.T_part_tcp
    x, z = T[:3, 0] / np.linalg.norm(T[:3, 0]), T[:3, 2] / np.linalg.norm(T[:3, 2])
    points = tool_points_part(tool, grasp)
    level = _LEVEL_SIN if isinstance(tool, ParallelJawTool) else 1.0
    sides = _flat_sides(part)
    near = (np.abs(sides.normals @ x) <= level) & (sides.normals @ z >= _STEEP_COS)
    # The approach itself straight down first.
    lying = [_lying(part, z)] + [sides.lying[k] for k in np.flatnonzero(near)]
    rests = []
    for R, floor, inside in lying:
        tilt = math.degrees(math.acos(float(np.clip(-(R @ z)[2], -1.0, 1.0))))
        room = float((points @ R.T)[:, 2].min()) - floor
        # How far it tips before it falls: a bar stood on its end is barely stable.
        tip = tip_angle_deg(inside, -floor)
        sure = stability(inside, -floor, margin_m, min_tip_deg)
        rests.append(Rest(R, tilt, inside, -floor, room, tilt - tip, sure, tip))
    return rests


_STEEP_COS = math.cos(math.radians(_MAX_TILT_DEG))
_Lying = tuple[NDArray[np.float64], float, float]  # R, the floor's height, support margin


@dataclass(frozen=True)
class _FlatSides:
    normals: NDArray[np.float64]  # (k, 3) the convex hull's distinct outward normals
    lying: tuple[_Lying, ...]  # the part lying on each


def _lying(part: Part, n: NDArray[np.float64]) -> _Lying:
    """The part turned so ``n`` points down: the rotation, the floor's height in the
    part frame turned, and how far the centre of mass lies inside its support."""
    R = rotation_between(n, np.array([0.0, 0.0, -1.0]))
    floor = float((part.mesh.vertices @ R.T)[:, 2].min())
    return R, floor, support_of(part, R)


@per_part
def _flat_sides(part: Part) -> _FlatSides:
    """The part lying on each flat side of its convex hull: a fact of the part, the
    same for each of its grasps."""
    normals = np.unique(np.round(part.mesh.convex_hull.face_normals, 6), axis=0)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return _FlatSides(normals, tuple(_lying(part, n) for n in normals))


def _no_rest_text(
    part: Part, grasp: Grasp, jaws: bool, rests: list[Rest], min_tip: float, clearance_m: float
) -> str:
    """Why no rest works: the straight-down rest, and the best of the tilted ones."""
    if jaws:
        lying_how, keeps = "with its jaws' approach pointing down", "keep the grasp axis level with"
        advice, tool = "a grasp whose axis lies along a flat side may stage", "the open fingers"
    else:
        lying_how, keeps = f"with grasp face {grasp.face_index} up", "bring"
        advice, tool = "choose a grasp on a face with a flat face opposite", "the cup"
    first = min(rests, key=lambda r: r.tilt_deg)
    parts = [f"{lying_how}: {_why(first, min_tip, clearance_m, tool)}"]
    tilted = [r for r in rests if r is not first and r.tilt_deg > 1e-3]
    within = f"the approach within {_MAX_TILT_DEG:.0f}° of vertical"
    if tilted:
        best = max(tilted, key=lambda r: min(r.tip_deg - min_tip, 1e3 * (r.room_m - clearance_m)))
        parts.append(
            f"nor on any of its {len(tilted)} flat sides that {keeps} {within} (best, tilted "
            f"{best.tilt_deg:.0f}°: {_why(best, min_tip, clearance_m, tool)})"
        )
    else:
        parts.append(f"and it has no flat side that {keeps} {within}")
    return f"cannot stage part {part.name!r} lying on the floor {'; '.join(parts)}; {advice}"


def _why(r: Rest, min_tip: float, clearance_m: float, tool: str) -> str:
    if not r.stable:
        return instability(r.inside_m, r.height_m, min_tip)
    if r.room_m < 0:
        return (
            f"{tool} would reach {-r.room_m * 1e3:.0f} mm into the floor "
            f"({clearance_m * 1e3:.0f} mm above it needed)"
        )
    return (
        f"{tool} would clear the floor by only {r.room_m * 1e3:.1f} mm "
        f"({clearance_m * 1e3:.0f} mm needed)"
    )


def tool_points_part(tool: Tool, grasp: Grasp) -> NDArray[np.float64]:
    """(k, 3) points bounding the tool's shapes (jaws open round the part), in the
    part frame: a box's corners, a cylinder's end circles."""
    opened = (
        tool.with_opening(tool.approach_width_m(grasp.width_m))
        if isinstance(tool, ParallelJawTool)
        else tool
    )
    T_part_flange = grasp.T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    a = 2.0 * math.pi * np.arange(_RIM_POINTS) / _RIM_POINTS
    out = []
    for shape in opened.collision_shapes():
        if shape.kind == "box":
            local = signs * np.asarray(shape.half_extents_m, dtype=float)
        else:  # a cylinder or capsule along its z: the circles at its ends
            ring = np.c_[shape.radius_m * np.cos(a), shape.radius_m * np.sin(a)]
            h = shape.half_length_m
            local = np.vstack([np.c_[ring, np.full(len(a), -h)], np.c_[ring, np.full(len(a), h)]])
        T = T_part_flange @ shape.T_flange_shape
        out.append(local @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)
