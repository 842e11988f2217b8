"""The arms a plan names, rebuilt for drawing: kinematics and link primitives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.plan import Plan
from furniplan.robot.arm_collision import LinkShape, arm_shapes, pedestal_shape
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool import VacuumTool
from furniplan.robot.workcell import Workcell, default_workcell


@dataclass(frozen=True, eq=False)
class ArmView:
    """One arm to draw: its kinematics, its moving primitives and its static pedestal."""

    name: str
    kinematics: ArmKinematics
    shapes: tuple[LinkShape, ...]
    pedestal: LinkShape

    def segments_at(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, s, 2, 3) world end points of each primitive's axis at joints q (n, 6)."""
        frames = self.kinematics.link_frames(q)  # (n, 7, 4, 4)
        links = np.array([s.link for s in self.shapes])
        T = frames[:, links] @ np.stack([s.T_link_shape for s in self.shapes])  # (n, s, 4, 4)
        half = np.array([s.half_length_m for s in self.shapes])[None, :, None]
        axis = T[..., :3, 2] * half
        return np.stack([T[..., :3, 3] - axis, T[..., :3, 3] + axis], axis=2)


def plan_workcell(plan: Plan) -> Workcell | None:
    """The paper's workcell with the plan's arm model, base poses and tool, or None
    without arms."""
    if not plan.arm_model or not plan.T_world_base:
        return None
    bases = {name: T[:3, 3].tolist() for name, T in plan.T_world_base.items()}
    tool = VacuumTool(length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m)
    cell = default_workcell(plan.arm_model, bases=bases, tool=tool)
    mounts = tuple(
        type(m)(m.name, np.asarray(plan.T_world_base[m.name], dtype=float)) for m in cell.mounts
    )
    return Workcell(cell.arm, cell.tool, mounts, cell.floor_z, cell.pedestal_radius_m)


def arm_views(plan: Plan) -> tuple[ArmView, ...]:
    """One ``ArmView`` per arm of the plan's workcell (none without arms)."""
    cell = plan_workcell(plan)
    if cell is None:
        return ()
    shapes = arm_shapes(cell.arm, cell.tool)
    return tuple(
        ArmView(
            name,
            cell.kinematics(name),
            shapes,
            pedestal_shape(cell.mount(name).T_world_base, cell.pedestal_radius_m, cell.floor_z),
        )
        for name in cell.arm_names
    )
