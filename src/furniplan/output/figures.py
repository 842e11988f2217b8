"""PNG figures of a plan: the exploded view (paper Fig. 4) and the step storyboard."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from matplotlib.figure import Figure
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.output.colours import part_colours
from furniplan.output.draw3d import Drawn, draw_parts, frame_axes, frame_view, png_bytes
from furniplan.output.files import write_atomic
from furniplan.output.frame import assembly_in_plan_frame, final_pose
from furniplan.output.timeline import step_spans
from furniplan.output.tool_meshes import placing_tool_pose, tool_mesh
from furniplan.output.workcell_view import plan_tool
from furniplan.plan import Plan

EXPLODE_FRACTION = 0.45
"""How far parts move out in the exploded view, as a fraction of the assembly's largest side."""

_GREY = (0.78, 0.78, 0.76)
_TOOL = (0.2, 0.2, 0.22)


def _order(plan: Plan, asm: Assembly) -> tuple[str, ...]:
    return plan.disassembly.assembly_order if plan.disassembly is not None else asm.names


def _world_bounds(asm: Assembly, poses: dict[str, NDArray[np.float64]]) -> NDArray[np.float64]:
    pts = np.concatenate(
        [trimesh.bounds.corners(asm.part(n).mesh.bounds) @ T[:3, :3].T + T[:3, 3]
         for n, T in poses.items()]
    )  # fmt: skip
    return np.array([pts.min(axis=0), pts.max(axis=0)])


def exploded_figure(plan: Plan, assembly: Assembly) -> Figure:
    """Every part moved out along its removal direction, numbered in assembly order."""
    asm = assembly_in_plan_frame(assembly, plan)
    order = _order(plan, asm)
    colours = part_colours(list(order))
    shift = EXPLODE_FRACTION * asm.largest_dimension_m
    poses: dict[str, NDArray[np.float64]] = {}
    for name in order:
        T = final_pose(asm, plan, name).copy()
        if plan.disassembly is not None:
            T[:3, 3] += shift * plan.disassembly.path(name).direction
        poses[name] = T
    b = _world_bounds(asm, poses)
    view = frame_view(b[0], b[1])
    fig = Figure(figsize=(7.5, 6.5))
    ax: Any = fig.add_axes((0.0, 0.05, 1.0, 0.88))
    draw_parts(ax, view, [Drawn(asm.part(n).mesh, poses[n], colours[n]) for n in order],
               edges=False)  # fmt: skip
    for i, name in enumerate(order):
        home = final_pose(asm, plan, name)[:3, 3]
        # Under the parts, as the 3D axes drew its lines.
        ax.plot(*view.xy(np.stack([home, poses[name][:3, 3]])).T, ls=":", lw=0.8, color="0.4",
                zorder=0.5)  # fmt: skip
        top = poses[name][:3, 3] + [0, 0, asm.part(name).world_axes_vertices[:, 2].max()]
        ring = {"boxstyle": "circle,pad=0.25", "fc": "white", "ec": colours[name]}
        ax.text(*view.xy(top), f"{i + 1}", fontsize=13, fontweight="bold", ha="center",
                va="bottom", zorder=10, bbox=ring)  # fmt: skip
    frame_axes(ax)
    fig.suptitle(f"{plan.assembly}: exploded view, numbered in assembly order", fontsize=12)
    fig.text(
        0.5, 0.02, "   ".join(f"{i + 1} {n}" for i, n in enumerate(order)),
        ha="center", fontsize=8, wrap=True,
    )  # fmt: skip
    return fig


def storyboard_figure(plan: Plan, assembly: Assembly) -> Figure:
    """One panel per assembly step: parts already placed in grey, the new one in colour
    with its finishing path (blue) ending at home and the placing arm's own tool
    (cup, or jaws closed on the part) holding it there."""
    asm = assembly_in_plan_frame(assembly, plan)
    spans = step_spans(plan)
    order = _order(plan, asm)
    colours = part_colours(list(order))
    homes = {n: final_pose(asm, plan, n) for n in asm.names}
    lo, hi = _world_bounds(asm, homes)
    if plan.disassembly is not None:
        for s in spans:
            path = plan.disassembly.finishing_path(s.part)[:, :3, 3]
            lo, hi = np.minimum(lo, path.min(axis=0)), np.maximum(hi, path.max(axis=0))
    n = max(len(spans), 1)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(3.2 * cols, 3.3 * rows + 0.5))
    view = frame_view(lo, hi)
    if not spans:
        ax = fig.add_subplot()
        draw_parts(ax, view, [Drawn(asm.part(n).mesh, homes[n], _GREY) for n in asm.names])
        frame_axes(ax)
        ax.set_title(f"no steps: {plan.reason or 'no assembly sequence'}", fontsize=9, y=1.0)
        return fig
    steps = {s.index: s for s in plan.steps}
    for k, span in enumerate(spans):
        ax = fig.add_subplot(rows, cols, k + 1)
        items = [Drawn(asm.part(p.part).mesh, homes[p.part], _GREY, 0.4) for p in spans[:k]]
        items.append(Drawn(asm.part(span.part).mesh, homes[span.part], colours[span.part]))
        step = steps.get(span.index)
        if step is not None and step.arm in plan.T_world_base:
            tool = plan_tool(plan, step.arm)
            T, width = placing_tool_pose(plan, step, homes[span.part], tool)
            items.append(Drawn(tool_mesh(tool, width), T, _TOOL))
        draw_parts(ax, view, items)
        if plan.disassembly is not None:
            path = view.xy(plan.disassembly.finishing_path(span.part)[:, :3, 3])
            ax.plot(*path.T, color=(0.05, 0.25, 1.0), lw=2.0, zorder=5)
            ax.scatter(path[0, 0], path[0, 1], color=(0.05, 0.25, 1.0), s=14, zorder=5)
        frame_axes(ax)
        arm = f" · arm {span.arm}" if span.arm else ""
        # At the panel's top: placed, not fitted round hidden ticks at every draw.
        ax.set_title(f"{k + 1}. {span.part}{arm}", fontsize=10, y=1.0)
    fig.suptitle(f"{plan.assembly}: assembly steps", fontsize=12)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.92, wspace=0.02, hspace=0.08)
    return fig


def write_exploded_png(plan: Plan, assembly: Assembly, path: Path) -> Path:
    """Write the exploded view to ``path`` (PNG, atomically)."""
    return write_atomic(path, png_bytes(exploded_figure(plan, assembly)))


def write_storyboard_png(plan: Plan, assembly: Assembly, path: Path) -> Path:
    """Write the storyboard, one panel per assembly step, to ``path`` (PNG, atomically)."""
    return write_atomic(path, png_bytes(storyboard_figure(plan, assembly), dpi=90))
