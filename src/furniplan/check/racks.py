"""The staging racks a plan records, and the fixed boxes of its cell, as the checker
sees them: each wall a fixed box, in the collision replay like a part that never
moves (arms, tools and carried parts must keep clear of it), and every staged part
clear of every wall where it waits."""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import bvh
from furniplan.plan import Plan


@dataclass(frozen=True, eq=False)
class Wall:
    """A rack's wall: its pose (4, 4), its mesh as a coal BVH (centred on its frame)
    and the radius about its centre that holds it."""

    T_world_box: NDArray[np.float64]
    model: coal.BVHModelOBBRSS
    radius_m: float


def rack_walls(plan: Plan) -> dict[str, Wall]:
    """Wall name → the wall, for every rack of the plan's steps."""
    out = {}
    for st in plan.steps:
        for w in st.rack:
            half = np.asarray(w.half_extents_m, dtype=float)
            box = trimesh.creation.box(extents=2.0 * half)
            T = np.asarray(w.T_world_box, dtype=float)
            out[w.name] = Wall(T, bvh(box), float(np.linalg.norm(half)))
    return out


def cell_obstacles(plan: Plan) -> dict[str, Wall]:
    """The fixed boxes of the plan's cell (its record's ``obstacles``: a tool changer's
    stand among them), as walls that never move: "obstacle <name>" → the wall."""
    out = {}
    for o in (plan.cell or {}).get("obstacles", []):
        half = 0.5 * np.asarray(o["size_m"], dtype=float)
        yaw = np.radians(float(o.get("yaw_deg", 0.0)))
        T = np.eye(4)
        T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        T[:3, 3] = np.asarray(o["centre_m"], dtype=float)
        box = trimesh.creation.box(extents=2.0 * half)
        out[f"obstacle {o['name']}"] = Wall(T, bvh(box), float(np.linalg.norm(half)))
    return out


def staged_wall_problems(
    plan: Plan,
    walls: dict[str, Wall],
    bvhs: dict[str, coal.BVHModelOBBRSS],
    collision_m: float,
) -> list[str]:
    """Each staged part that sinks more than ``collision_m`` into a wall where it waits."""
    req = coal.CollisionRequest()
    req.security_margin = -collision_m
    out = []
    for st in plan.steps:
        T = np.asarray(st.T_world_staged, dtype=float)
        tf = coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
        for name, w in walls.items():
            wtf = coal.Transform3s(
                np.ascontiguousarray(w.T_world_box[:3, :3]),
                np.ascontiguousarray(w.T_world_box[:3, 3]),
            )
            if coal.collide(bvhs[st.part], tf, w.model, wtf, req, coal.CollisionResult()):
                out.append(f"step {st.index}: staged part {st.part!r} sinks into {name!r}")
    return out
