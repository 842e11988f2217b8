"""The arms a plan names, rebuilt for drawing: kinematics, link primitives and each
arm's own tool (the plan's ``workcell.tools``), its jaws opened as the plan has them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.cell import plan_cell
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.link_shapes import LinkShape, arm_shapes, pedestal_shape
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool
from furniplan.robot.tool_specs import tool_from_dict
from furniplan.robot.workcell import Workcell


@dataclass(frozen=True, eq=False)
class ArmView:
    """One arm to draw: its kinematics, its moving primitives (links, then its tool's
    shapes), its static pedestal and its tool."""

    name: str
    kinematics: ArmKinematics
    shapes: tuple[LinkShape, ...]
    pedestal: LinkShape
    tool: Tool
    changes: tuple[tuple[str, Tool], ...] = ()
    """In a plan with tool changes: every tool the arm carries (spec, tool), the first
    ``tool``; each one's shapes follow the links in ``shapes``, in this order."""

    @property
    def tool_indices(self) -> NDArray[np.int_]:
        """Indices into ``shapes`` of the tool's shapes (the last ones)."""
        n = len(self.tool.collision_shapes())
        return np.arange(len(self.shapes) - n, len(self.shapes))

    @property
    def tool_slices(self) -> list[tuple[str, Tool, NDArray[np.int_]]]:
        """Per tool the arm carries (one without changes): its spec ("" for the one),
        the tool and the indices into ``shapes`` of its shapes."""
        if not self.changes:
            return [("", self.tool, self.tool_indices)]
        out, end = [], len(self.shapes)
        for spec, tool in reversed(self.changes):
            n = len(tool.collision_shapes())
            out.append((spec, tool, np.arange(end - n, end)))
            end -= n
        return out[::-1]

    def poses_at(
        self, q: NDArray[np.float64], widths_m: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """(n, s, 4, 4) world pose of each primitive at joints q (n, 6); with
        ``widths_m`` (n,), a parallel-jaw tool's fingers opened that far apart."""
        frames = self.kinematics.link_frames(q)  # (n, 7, 4, 4)
        links = np.array([s.link for s in self.shapes])
        T = frames[:, links] @ np.stack([s.T_link_shape for s in self.shapes])  # (n, s, 4, 4)
        for _, tool, idx in self.tool_slices:
            if widths_m is None or not isinstance(tool, ParallelJawTool):
                continue
            widths_m = np.asarray(widths_m, dtype=float)
            for w in np.unique(widths_m):
                at = np.flatnonzero(widths_m == w)
                shapes = tool.with_opening(float(w)).collision_shapes()
                T_flange = np.stack([s.T_flange_shape for s in shapes])  # (b, 4, 4)
                T[at[:, None], idx[None, :]] = frames[at, 6][:, None] @ T_flange[None]
        return T

    def segments_at(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, s, 2, 3) world end points of each primitive's axis at joints q (n, 6)."""
        T = self.poses_at(q)
        half = np.array([s.half_length_m for s in self.shapes])[None, :, None]
        axis = T[..., :3, 2] * half
        return np.stack([T[..., :3, 3] - axis, T[..., :3, 3] + axis], axis=2)


def plan_tool(plan: Plan, arm: str) -> Tool:
    """The tool ``arm`` carries in ``plan``: its ``workcell.tools`` record, or (1.x
    plans) the plan's suction cup."""
    rec = plan.tools.get(arm)
    if rec is not None:
        return tool_from_dict(rec)
    return VacuumTool(length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m)


def plan_workcell(plan: Plan) -> Workcell | None:
    """The cell ``plan`` was planned in (its recorded cell; the paper's for older plans),
    with the plan's base poses and tools, or None without arms."""
    return plan_cell(plan)


def arm_views(plan: Plan) -> tuple[ArmView, ...]:
    """One ``ArmView`` per arm of the plan's workcell (none without arms)."""
    cell = plan_workcell(plan)
    if cell is None:
        return ()
    out = []
    for name in cell.arm_names:
        tool = plan_tool(plan, name)
        shapes = arm_shapes(cell.model_of(name), tool)
        records = plan.arm_tools.get(name, {})
        changes: tuple[tuple[str, Tool], ...] = ()
        if len(records) > 1:  # every tool it carries on its flange, each shown in its time
            changes = tuple((spec, tool_from_dict(dict(r))) for spec, r in records.items())
            links = shapes[: len(shapes) - len(tool.collision_shapes())]
            shapes = links + tuple(
                s for _, t in changes
                for s in arm_shapes(cell.model_of(name), t)[len(links):]
            )  # fmt: skip
        out.append(
            ArmView(
                name,
                cell.kinematics(name),
                shapes,
                pedestal_shape(cell.mount(name).T_world_base, cell.pedestal_of(name), cell.floor_z),
                tool,
                changes,
            )
        )
    return tuple(out)


def jaw_widths(plan: Plan, times: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """Arm → (n,) pads apart at ``times`` (n,), metres (0 for a suction cup): closed
    on the part while holding it, open to approach and after release, as the
    simulator has them (``PlanTimeline.jaw_width``)."""
    tl = PlanTimeline(plan)
    return {
        a: np.array([tl.jaw_width(a, float(t)) for t in times], dtype=float)
        for a in plan.T_world_base
    }
