"""Whether a cell's arms reach the furniture, before any planning (``furniplan inspect``).

Per part, at its final pose as modelled (inspect does not turn the assembly onto
another face): the arms whose closed-form inverse kinematics, within the cell's
joint limits, puts the TCP of the arm's first tool on offer at one of the poses a
suction cup holds the part by (``reach_models.face_poses``: the centre of one of
its largest flat faces, the TCP's z axis into it), and, per arm, how far the
part's nearest point lies beyond the TCP's reach from the shoulder (negative:
within it).

Per arm, the work area against its TCP reach (from the shoulder centre): the
farthest point of the assembly, and each staging region's nearest and farthest
point on the surface (z = 0); with no staging regions (parts wait anywhere on the
surface), how far from the base's axis the TCP reaches the surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from furniplan.robot.reach_models import face_poses, reached
from furniplan.robot.tool_specs import make_tool
from furniplan.robot.workcell import Workcell

if TYPE_CHECKING:
    from furniplan.geometry.assembly import Assembly
    from furniplan.geometry.part import Part
    from furniplan.robot.kinematics import ArmKinematics


@dataclass(frozen=True)
class PartReach:
    """One part at its final pose. arms: those reaching one of its face poses (in
    the cell's order); faces: how many face poses were tried; beyond_m: arm → the
    distance of the part's nearest point from its shoulder less its TCP reach."""

    name: str
    arms: tuple[str, ...]
    faces: int
    beyond_m: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class ArmArea:
    """One arm's work area. reach_m: its TCP reach from the shoulder; farthest_m: of
    the assembly's farthest point from it; regions: per staging region (x_min, y_min,
    x_max, y_max), its nearest and farthest point's distance; surface_radius_m: how
    far from the base's axis the TCP reaches the surface (z = 0), 0 when it does not."""

    arm: str
    model: str
    tool: str
    reach_m: float
    farthest_m: float
    regions: tuple[tuple[tuple[float, float, float, float], float, float], ...]
    surface_radius_m: float


@dataclass(frozen=True)
class WorkReach:
    """The reach report of one assembly in one cell."""

    cell: str
    parts: tuple[PartReach, ...]
    arms: tuple[ArmArea, ...]


def reach_cell(cell: Workcell) -> Workcell:
    """``cell`` with each arm's first tool on offer on it (the cell's tool when it
    offers none): the tool a plan starts with under ``--tool auto``."""
    tools = {a: make_tool(offer[0]) for a in cell.arm_names if (offer := cell.offer_of(a))}
    return cell.with_tools(tools)


def work_reach(assembly: Assembly, cell: Workcell) -> WorkReach:
    """The reach report of ``assembly`` (as modelled) in ``cell`` (see the module)."""
    cell = reach_cell(cell)
    kins = {a: cell.kinematics(a) for a in cell.arm_names}
    parts = tuple(_part_reach(p, cell, kins) for p in assembly.parts)
    points = np.vstack([_hull_points(p) for p in assembly.parts])
    arms = tuple(_arm_area(cell, a, points) for a in cell.arm_names)
    return WorkReach(cell.name, parts, arms)


def _hull_points(part: Part) -> NDArray[np.float64]:
    """(n, 3) the part's convex hull vertices at its final pose, world frame."""
    T = part.T_world_part
    hull = np.asarray(part.mesh.convex_hull.vertices, dtype=float)
    return np.asarray(hull @ T[:3, :3].T + T[:3, 3], dtype=float)


def _part_reach(part: Part, cell: Workcell, kins: dict[str, ArmKinematics]) -> PartReach:
    poses = face_poses(part, part.T_world_part)
    points = _hull_points(part)
    arms, beyond = [], []
    for a, kin in kins.items():
        if len(poses) and reached(kin, poses).any():
            arms.append(a)
        nearest = float(np.linalg.norm(points - cell.shoulder_centre(a), axis=1).min())
        beyond.append((a, nearest - cell.tcp_reach_of(a)))
    return PartReach(part.name, tuple(arms), len(poses), tuple(beyond))


def _arm_area(cell: Workcell, arm: str, points: NDArray[np.float64]) -> ArmArea:
    shoulder, reach = cell.shoulder_centre(arm), cell.tcp_reach_of(arm)
    farthest = float(np.linalg.norm(points - shoulder, axis=1).max())
    regions = []
    for region in cell.staging:
        x0, y0, x1, y1 = region
        gap = np.array([np.clip(shoulder[0], x0, x1), np.clip(shoulder[1], y0, y1)])
        nearest = math.hypot(float(np.linalg.norm(gap - shoulder[:2])), float(shoulder[2]))
        corners = np.array([[x, y, 0.0] for x in (x0, x1) for y in (y0, y1)])
        regions.append((region, nearest, float(np.linalg.norm(corners - shoulder, axis=1).max())))
    height = float(shoulder[2])
    radius = math.sqrt(reach**2 - height**2) if reach > abs(height) else 0.0
    return ArmArea(
        arm, cell.model_of(arm).name, cell.tool_of(arm).spec, reach, farthest,
        tuple(regions), radius,
    )  # fmt: skip


def reach_dict(report: WorkReach) -> dict[str, Any]:
    """The report as plain data (metres, to a micrometre), for ``inspect --json``."""
    return {
        "cell": report.cell,
        "parts": [
            {
                "name": p.name,
                "arms": list(p.arms),
                "face_poses": p.faces,
                "beyond_reach_m": {a: _m(v) for a, v in p.beyond_m},
            }
            for p in report.parts
        ],
        "arms": [
            {
                "arm": a.arm,
                "model": a.model,
                "tool": a.tool,
                "reach_m": _m(a.reach_m),
                "assembly_farthest_m": _m(a.farthest_m),
                "staging_regions": [
                    {"region_m": list(r), "nearest_m": _m(n), "farthest_m": _m(f)}
                    for r, n, f in a.regions
                ],
                "surface_radius_m": _m(a.surface_radius_m),
            }
            for a in report.arms
        ],
    }


def _m(value: float) -> float:
    return round(float(value), 6)
