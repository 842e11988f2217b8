"""A PNG of a cell with no parts (``furniplan cell check FILE``): from above and from
the side, each arm's pedestal, its chain at the resting pose and its reach, the
table, the staging regions and the obstacles (a mesh with the boxes covering it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from furniplan.output.draw3d import png_bytes
from furniplan.output.files import write_atomic
from furniplan.robot.workcell import HOME_Q, Workcell

_ARM_COLOURS = ("tab:blue", "tab:orange")


def _box_corners(T: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(4, 2) a box's footprint corners."""
    hx, hy = half[:2]
    c = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return c @ T[:2, :2].T + T[:2, 3]


def cell_figure(cell: Workcell) -> Figure:
    """The cell from above (x-y) and from the side (x-z)."""
    fig = Figure(figsize=(11.0, 5.0))
    top: Any = fig.add_axes((0.07, 0.1, 0.41, 0.8))
    side: Any = fig.add_axes((0.55, 0.1, 0.42, 0.8))
    outline = cell.surface.outline
    if outline is not None:
        x0, y0, x1, y1 = outline
        h = cell.surface.table_height_m
        top.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="0.9", ec="0.5", label="table"))
        side.add_patch(Rectangle((x0, -h), x1 - x0, h, fc="0.9", ec="0.5"))
        side.axhline(-h, color="0.3", lw=1.0)
    side.axhline(0.0, color="0.5", lw=0.8, ls="--")
    for k, (x0, y0, x1, y1) in enumerate(cell.staging):
        top.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="none", ec="tab:green", ls="--",
                                label="staging" if k == 0 else None))  # fmt: skip
    for o in cell.obstacles:
        top.add_patch(Polygon(_box_corners(o.T_world_box, o.half_extents_m), fc="tab:red",
                              alpha=0.5))  # fmt: skip
        top.annotate(o.name, o.T_world_box[:2, 3], ha="center", fontsize=7)
        z, hz = o.T_world_box[2, 3], o.half_extents_m[2]
        xs = _box_corners(o.T_world_box, o.half_extents_m)[:, 0]
        side.add_patch(Rectangle((xs.min(), z - hz), np.ptp(xs), 2 * hz, fc="tab:red", alpha=0.5))
    _draw_meshes(top, side, cell)
    top.plot([0.0], [0.0], "k+", ms=12, label="work centre")
    for k, arm in enumerate(cell.arm_names):
        colour = _ARM_COLOURS[k % len(_ARM_COLOURS)]
        T = cell.mount(arm).T_world_base
        model = cell.model_of(arm)
        r = cell.pedestal_of(arm)
        top.add_patch(Circle(tuple(T[:2, 3]), r, fc=colour, alpha=0.35))
        reach = cell.tcp_reach_of(arm)
        top.add_patch(Circle(tuple(cell.shoulder_centre(arm)[:2]), reach, fc="none", ec=colour,
                             ls=":"))  # fmt: skip
        points = cell.kinematics(arm).link_frames(HOME_Q)[:, :3, 3]
        tcp = cell.kinematics(arm).tcp(HOME_Q)[:3, 3]
        chain = np.vstack([points, tcp])
        top.plot(chain[:, 0], chain[:, 1], "-o", color=colour, ms=3)
        side.plot(chain[:, 0], chain[:, 2], "-o", color=colour, ms=3)
        below = 0.0 if outline is None or _over(T, outline) else -cell.surface.table_height_m
        side.add_patch(Rectangle((T[0, 3] - r, below), 2 * r, T[2, 3] - below, fc=colour,
                                 alpha=0.35))  # fmt: skip
        changer = cell.changer_of(arm)
        if changer is not None:  # the dock: where the flange leaves a tool and takes one
            dock = changer.T_world_dock[:3, 3]
            top.plot([dock[0]], [dock[1]], "s", color=colour, ms=7, mfc="none")
            side.plot([dock[0]], [dock[2]], "s", color=colour, ms=7, mfc="none")
        label = f"{arm}: {model.name.upper()}, {cell.payload_of(arm):g} kg"
        offer = cell.offer_of(arm)
        if offer is not None:
            label += ", " + " ".join(offer)
        top.annotate(label, T[:2, 3], xytext=(0, -18 if k % 2 else 12),
                     textcoords="offset points", ha="center", fontsize=8, color=colour)  # fmt: skip
    for ax, (a, b) in ((top, ("x", "y")), (side, ("x", "z"))):
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(f"{a} (m)")
        ax.set_ylabel(f"{b} (m)")
        ax.grid(True, lw=0.3)
    _fit(top, cell, outline)
    side.set_xlim(top.get_xlim())
    side.set_ylim(min(-cell.surface.table_height_m, 0.0) - 0.05, 1.6)
    docks = " squares: tool changers' docks" if cell.changers else ""
    top.set_title(f"cell {cell.name!r} from above (dotted: each arm's reach;{docks})",
                  fontsize=9)  # fmt: skip
    side.set_title("from the side, the arms at rest", fontsize=9)
    return fig


def _draw_meshes(top: Any, side: Any, cell: Workcell) -> None:
    """Each mesh obstacle's triangles from above and from the side, its cover's boxes
    outlined from above (what the planner goes round)."""
    for m in cell.meshes:
        world = m.vertices_m @ m.T_world_mesh[:3, :3].T + m.T_world_mesh[:3, 3]
        triangles = world[m.faces]
        for ax, axes in ((top, [0, 1]), (side, [0, 2])):
            ax.add_collection(PolyCollection(list(triangles[:, :, axes]), fc="tab:red", ec="none",
                                             alpha=0.25))  # fmt: skip
        for b in m.cover:
            top.add_patch(Polygon(_box_corners(b.T_world_box, b.half_extents_m), fc="none",
                                  ec="tab:red", lw=0.5, ls=":"))  # fmt: skip
        top.annotate(m.name, world.mean(axis=0)[:2], ha="center", fontsize=7)


def _over(T: np.ndarray, outline: tuple[float, float, float, float]) -> bool:
    x0, y0, x1, y1 = outline
    return bool(x0 <= T[0, 3] <= x1 and y0 <= T[1, 3] <= y1)


def _fit(ax: Any, cell: Workcell, outline: tuple[float, float, float, float] | None) -> None:
    pts = [cell.mount(a).T_world_base[:2, 3] for a in cell.arm_names]
    reach = max(cell.tcp_reach_of(a) for a in cell.arm_names)
    lo = np.min(pts, axis=0) - reach
    hi = np.max(pts, axis=0) + reach
    if outline is not None:
        lo = np.minimum(lo, outline[:2])
        hi = np.maximum(hi, outline[2:])
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def write_cell_png(cell: Workcell, path: Path) -> Path:
    """The cell's figure written to ``path`` (atomically)."""
    return write_atomic(path, png_bytes(cell_figure(cell), dpi=100))
