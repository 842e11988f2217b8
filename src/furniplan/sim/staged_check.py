"""Staged parts under a disturbance: does each part stand while it waits?

MuJoCo's replay leaves a staged part alone, so a part balanced on a knife edge
stays up there and falls in a real cell at the first vibration. Here each staged
part stands alone on the floor (in its rack, if it waits in one; on the cell's
table, if it has one, where a part may overhang the edge) under gravity, tilted
``TILT_DEG`` about the edge of its support nearest its centre of mass (the way it
falls soonest; in a rack, of those square to its walls: across, the walls hold it;
on a table, the support ends at the table's edge), and is let go for as long as
it waits to be picked (at least ``MIN_WINDOW_S``: a part that falls from 2° is down
within a second; at most ``MAX_WINDOW_S``, a bound on the work). It falls when it
turns more than ``FALL_DEG`` from its staged pose. A part that stands rocks back and
settles; one whose tipping angle is under the tilt goes over. A lone body on the
floor steps in microseconds: a plan's minute of waiting for each of its parts costs
a fraction of a second.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from furniplan.plan import Plan
from furniplan.sim.arms import URGeometry, plan_table
from furniplan.sim.grip_checks import pose_error
from furniplan.sim.mjcf import PartBody, SceneOptions, build_scene

# Points this close to the lowest carry the part (as ``staging/resting.py``).
_SUPPORT_TOL_M = 1.0e-3
TILT_DEG = 2.0
MIN_WINDOW_S = 1.0
MAX_WINDOW_S = 300.0
FALL_DEG = 5.0
_PICKS = ("grip", "hold")
_COS_45 = float(np.cos(np.radians(45.0)))


@dataclass(frozen=True)
class StagedFall:
    """A staged part that did not stand the disturbance: its tilt when let go, how far
    it turned and moved from its staged pose by the end of ``window_s``."""

    step: int
    part: str
    tilt_deg: float
    window_s: float
    rotated_deg: float
    moved_mm: float

    def __str__(self) -> str:
        return (
            f"step {self.step}: staged part {self.part!r} falls when tilted "
            f"{self.tilt_deg:.0f}°: {self.rotated_deg:.0f}° turned, {self.moved_mm:.0f} mm "
            f"moved in {self.window_s:.1f} s of waiting"
        )


def staged_falls(
    plan: Plan,
    geometry: URGeometry,
    meshes: dict[str, trimesh.Trimesh],
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
) -> tuple[StagedFall, ...]:
    """The staged parts of ``plan`` that fall when tilted ``TILT_DEG`` (see module):
    those turned more than ``FALL_DEG`` from their staged pose at the end.

    meshes: each part's mesh in its frame (origin at its centre of mass); pieces:
    its convex pieces, as MuJoCo collides it."""
    falls = []
    table = plan_table(plan)
    options = SceneOptions(table=table)
    for st in plan.steps:
        T0 = np.asarray(st.T_world_staged, dtype=float)
        # A part in a rack is tilted along its walls: across, the walls hold it.
        along = st.rack[0].T_world_box[:2, 0] if st.rack else None
        top = None if table is None else table[1]
        T = tilted(T0, meshes[st.part], TILT_DEG, along, top)
        window = float(np.clip(_picked_at(plan, st.part, st.start_s), MIN_WINDOW_S, MAX_WINDOW_S))
        scene = build_scene({}, geometry, [PartBody(st.part, pieces[st.part], T)], options=options)
        m, d = scene.model, scene.data
        mujoco.mj_forward(m, d)
        for _ in range(int(round(window / m.opt.timestep))):
            mujoco.mj_step(m, d)
        moved, turned = pose_error(scene.part_pose(st.part), T0)
        if turned > FALL_DEG:
            falls.append(StagedFall(st.index, st.part, TILT_DEG, window, turned, moved))
    return tuple(falls)


def _picked_at(plan: Plan, part: str, fallback_s: float) -> float:
    """When an arm first takes ``part`` (it waits on the floor until then)."""
    times = [e.time_s for e in plan.events if e.part == part and e.kind in _PICKS]
    return min(times) if times else fallback_s


def tilted(
    T: NDArray[np.float64],
    mesh: trimesh.Trimesh,
    tilt_deg: float,
    along: NDArray[np.float64] | None = None,
    top: tuple[float, float, float, float] | None = None,
) -> NDArray[np.float64]:
    """``T`` turned by ``tilt_deg`` about the support edge nearest the centre of mass,
    lifting the part's far side (its centre of mass moves towards that edge); with
    ``along`` ((2,) a rack's walls' direction), the nearest of the edges facing along
    the walls; with ``top`` (x0, y0, x1, y1, a table's top), the support is what of
    the part's rests on the table."""
    world = mesh.vertices @ T[:3, :3].T + T[:3, 3]
    low = world[world[:, 2] <= world[:, 2].min() + _SUPPORT_TOL_M]
    com = T[:3, 3]
    try:
        hull = ConvexHull(low[:, :2])
        if top is not None:
            hull = ConvexHull(_clipped(low[hull.vertices, :2], top))
        # Hull equations a·x + b·y + c <= 0 inside, (a, b) the outward unit normal.
        near = hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]
        if along is not None:
            # Only the edges square to the walls (within 45°) let it fall in a rack.
            near = np.where(np.abs(hull.equations[:, :2] @ along) >= _COS_45, near, -np.inf)
        k = int(np.argmax(near))
        normal, offset = hull.equations[k, :2], hull.equations[k, 2]
    except (QhullError, ValueError):
        # On a line or a point: fall towards the horizontal x axis of the support.
        normal, offset = np.array([1.0, 0.0]), -float(low[:, 0].max())
    # A point on the edge beneath the centre of mass, on the floor.
    pivot = np.r_[com[:2] - (normal @ com[:2] + offset) * normal, world[:, 2].min()]
    axis = np.cross([0.0, 0.0, 1.0], np.r_[normal, 0.0])  # z × n: moves the COM along n
    R = trimesh.transformations.rotation_matrix(np.radians(tilt_deg), axis, pivot)
    return np.asarray(R @ T, dtype=float)


def _clipped(
    polygon: NDArray[np.float64], box: tuple[float, float, float, float]
) -> NDArray[np.float64]:
    """The convex ``polygon`` (n, 2, in order) cut to the rectangle ``box`` (x0, y0,
    x1, y1), one side at a time (Sutherland–Hodgman)."""
    pts = np.asarray(polygon, dtype=float)
    x0, y0, x1, y1 = box
    # Each side as (axis, bound, sign): inside where sign * (p[axis] - bound) >= 0.
    for axis, bound, sign in ((0, x0, 1.0), (0, x1, -1.0), (1, y0, 1.0), (1, y1, -1.0)):
        if len(pts) == 0:
            break
        side = sign * (pts[:, axis] - bound)
        nxt, side_n = np.roll(pts, -1, axis=0), np.roll(side, -1)
        out = []
        for p, q, a, b in zip(pts, nxt, side, side_n, strict=True):
            if a >= 0.0:
                out.append(p)
            if (a >= 0.0) != (b >= 0.0):
                out.append(p + (q - p) * (a / (a - b)))
        pts = np.array(out, dtype=float).reshape(-1, 2)
    return pts
