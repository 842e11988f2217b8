"""Whether the suction tool fits at a point of a face at the part's final pose: a
cylinder of the cup's radius along the outward normal, as long as the tool,
free of the other parts, of the floor and of the part itself."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, transform3s, winding_numbers
from furniplan.geometry.part import Part
from furniplan.geometry.part_memo import per_part
from furniplan.grasps.suction.face_layouts import FaceLayout
from furniplan.grasps.suction.face_regions import FaceRegion
from furniplan.robot.tool import VacuumTool

# The cup's disc keeps this far from a face's edges and holes; the tool, this far from
# the other parts and the floor.
EDGE_MARGIN_M = 0.003
TOOL_CLEARANCE_M = 0.003


@dataclass(frozen=True)
class ToolCheck:
    """The tool being fitted: cup diameter, tool length, edge margin, clearance (metres)."""

    cup_diameter_m: float
    tool_length_m: float
    margin_m: float = EDGE_MARGIN_M
    clearance_m: float = TOOL_CLEARANCE_M

    @staticmethod
    def of(cup: VacuumTool) -> ToolCheck:
        """The check of ``cup``, with the default margin and clearance."""
        return ToolCheck(cup.cup_diameter_m, cup.length_m)

    @property
    def radius(self) -> float:
        return 0.5 * self.cup_diameter_m


@dataclass(frozen=True, eq=False)
class ToolObstacles:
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
    def build(part: Part, assembly: Assembly, present: tuple[str, ...] | None) -> ToolObstacles:
        others = [
            p
            for p in assembly.parts
            if p.name != part.name and (present is None or p.name in present)
        ]
        return ToolObstacles(
            names=tuple(p.name for p in others),
            parts=tuple(others),
            models=tuple(_bvh_of(p) for p in others),
            poses=tuple(transform3s(p.T_world_part) for p in others),
            bounds=np.array([p.bounds for p in others]).reshape(-1, 2, 3),
            self_model=_bvh_of(part),
            triangles=tuple(_world_axes_triangles(p) for p in others),
            poses_np=np.array([p.T_world_part[:3, 3] for p in others]).reshape(-1, 3),
        )


@per_part
def _bvh_of(part: Part) -> coal.BVHModelOBBRSS:
    return bvh(part.mesh)


@per_part
def _world_axes_triangles(part: Part) -> NDArray[np.float64]:
    """(f, 3, 3) the part's triangles turned to the world's axes, about its origin."""
    return np.asarray(part.mesh.triangles) @ part.T_world_part[:3, :3].T


def tool_at(part: Part, region: FaceRegion, uv: NDArray[np.float64], check: ToolCheck) -> tuple:
    """The tool standing on the face at ``uv``, at the part's pose: (cylinder, its pose,
    a probe point just off the disc centre). Whether it comes near the floor, and its
    box, are ``tool_boxes``'.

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


def tool_boxes(
    part: Part, region: FaceRegion, uv: NDArray[np.float64], check: ToolCheck
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """For every point (m, 2) of a face: whether ``tool_at``'s tool there comes nearer
    the floor than the clearance (m,), and its box's low and high corners grown by the
    clearance (m, 3) each (the same numbers as ``tool_at``, for all points at once)."""
    r, length, gap = check.radius, check.tool_length_m, check.clearance_m
    n = region.basis[2]
    R_world = part.T_world_part[:3, :3]
    centres = (region.to_part(uv) + 0.5 * length * n) @ R_world.T + part.T_world_part[:3, 3]
    axis = R_world @ n
    ends = centres[:, None, :] + np.array([-0.5 * length, 0.5 * length])[None, :, None] * axis
    lowest = ends[:, :, 2].min(axis=1) - r * np.sqrt(max(0.0, 1.0 - axis[2] ** 2))
    return lowest < gap, ends.min(axis=1) - r - gap, ends.max(axis=1) + r + gap


class ToolHits:
    """What blocks the tool standing on face ``lay`` at each of its points: part names,
    the floor, the part itself (``tool_at``'s tool must keep ``clearance_m`` from
    them). Each pair is decided once per plan (kept in ``lay``)."""

    def __init__(self, part: Part, lay: FaceLayout, check: ToolCheck, obstacles: ToolObstacles):
        assert lay.region is not None
        self.part, self.lay, self.check, self.obstacles = part, lay, check, obstacles
        length, gap = check.tool_length_m, check.clearance_m
        boxes = lay.boxes.get((length, gap))
        if boxes is None:
            boxes = lay.boxes[(length, gap)] = tool_boxes(part, lay.region, lay.uv, check)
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
            tool = lay.tools[(i, length, gap)] = tool_at(
                self.part, lay.region, lay.uv[i], self.check
            )
        return tool


def _meets_itself(
    region: FaceRegion, uv: NDArray[np.float64], check: ToolCheck, obstacles: ToolObstacles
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
