"""The fixed boxes of a plan, as the checker sees them: the walls of the staging racks
it records and the obstacles of its cell record (fences, stands, a column). Each is in
the collision replay like a part that never moves (arms, tools and carried parts must
keep clear of it), and every staged part is clear of every one where it waits."""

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
    """Each obstacle of the plan's cell record, by "obstacle 'name'": its box
    (``centre_m``, ``size_m``, ``yaw_deg`` about z), or its mesh itself (``mesh``:
    ``vertices_m``, ``faces``, placed by ``centre_m`` and ``yaw_deg``), never the boxes
    the planner went round."""
    out = {}
    for k, o in enumerate((plan.cell or {}).get("obstacles", [])):
        yaw = np.radians(float(o.get("yaw_deg", 0.0)))
        T = np.eye(4)
        T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        T[:3, 3] = np.asarray(o.get("centre_m", (0.0, 0.0, 0.0)), dtype=float)
        if "mesh" in o:
            vertices = np.asarray(o["mesh"]["vertices_m"], dtype=float).reshape(-1, 3)
            mesh = trimesh.Trimesh(vertices, np.asarray(o["mesh"]["faces"]), process=False)
            radius = float(np.linalg.norm(vertices, axis=1).max())
        else:
            half = 0.5 * np.asarray(o["size_m"], dtype=float)
            mesh, radius = trimesh.creation.box(extents=2.0 * half), float(np.linalg.norm(half))
        out[f"obstacle {o.get('name', k)!r}"] = Wall(T, bvh(mesh), radius)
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
