"""An arm's tool as triangle meshes for the figures: boxes for a gripper's palm,
fingers and pads, cylinders for a suction tube and cup, in the flange frame."""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.plan import Plan, Step
from furniplan.plan_timeline import PlanTimeline
from furniplan.robot.tool import Tool


def tool_mesh(tool: Tool, width_m: float = 0.0) -> trimesh.Trimesh:
    """The tool's shapes as one mesh in the flange frame, a gripper's pads ``width_m``
    apart (ignored by a cup)."""
    if tool.kind == "parallel":
        tool = tool.with_opening(width_m)
    pieces = []
    for s in tool.collision_shapes():
        if s.kind == "box":
            m = trimesh.creation.box(extents=2.0 * np.asarray(s.half_extents_m, dtype=float))
        else:
            m = trimesh.creation.cylinder(
                radius=s.radius_m, height=2.0 * s.half_length_m, sections=24
            )
        m.apply_transform(np.asarray(s.T_flange_shape, dtype=float))
        pieces.append(m)
    mesh = trimesh.util.concatenate(pieces)
    assert isinstance(mesh, trimesh.Trimesh)
    return mesh


def placing_tool_pose(
    plan: Plan, step: Step, T_world_home: NDArray[np.float64], tool: Tool
) -> tuple[NDArray[np.float64], float]:
    """(4, 4) ``T_world_flange`` of the placing arm as its part arrives home, and the
    pads apart then (``PlanTimeline.jaw_width``: closed on the part)."""
    held = [g for g in step.segments if g.arm == step.arm and g.part == step.part]
    t = max((g.end_s for g in held), default=step.end_s)
    T_world_flange = T_world_home @ step.grasp.T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
    return T_world_flange, PlanTimeline(plan).jaw_width(step.arm, t)
