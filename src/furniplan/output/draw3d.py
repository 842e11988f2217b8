"""Drawing part meshes into matplotlib 3D axes (headless: figures render with Agg)."""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
from numpy.typing import NDArray

_LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


@dataclass(frozen=True, eq=False)
class Drawn:
    """One part to draw: mesh (part frame), pose (4, 4), RGB colour and opacity."""

    mesh: trimesh.Trimesh
    T_world_part: NDArray[np.float64]
    colour: tuple[float, float, float]
    alpha: float = 1.0


def draw_parts(ax: Any, items: list[Drawn], edges: bool = True) -> None:
    """Draw parts flat-shaded, with their sharp edges, as ONE collection so that
    matplotlib sorts faces across parts (it sorts whole collections otherwise)."""
    if not items:
        return
    polys, colours, lines, edge_colours = [], [], [], []
    for it in items:
        R, t = it.T_world_part[:3, :3], it.T_world_part[:3, 3]
        v = it.mesh.vertices @ R.T + t
        shade = 0.45 + 0.55 * np.abs((it.mesh.face_normals @ R.T) @ _LIGHT)
        rgb = np.clip(np.asarray(it.colour)[None, :] * shade[:, None], 0.0, 1.0)
        polys.append(v[it.mesh.faces])
        colours.append(np.column_stack([rgb, np.full(len(rgb), it.alpha)]))
        sharp = it.mesh.face_adjacency_edges[it.mesh.face_adjacency_angles > np.radians(20)]
        lines.append(v[sharp])
        edge_colours.append(np.tile([0.1, 0.1, 0.1, 0.6 * it.alpha], (len(sharp), 1)))
    ax.add_collection3d(
        Poly3DCollection(np.concatenate(polys), facecolors=np.concatenate(colours), linewidths=0)
    )
    if edges:
        ax.add_collection3d(
            Line3DCollection(
                np.concatenate(lines), colors=np.concatenate(edge_colours), linewidths=0.6
            )
        )


def frame_axes(ax: Any, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
    """Equal-scale limits around the box [lo, hi] (3,), no axis clutter, a standard view."""
    centre, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1e-3) * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(centre[2] - half, lo[2] - 0.01), max(centre[2] - half, lo[2] - 0.01) + 2 * half)
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    ax.view_init(elev=24, azim=-58)
    ax.set_axis_off()


def png_bytes(fig: Figure, dpi: int = 110, metadata: dict[str, str] | None = None) -> bytes:
    """The figure as PNG; ``metadata`` become PNG text chunks (the plan id)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="white", metadata=metadata)
    return buf.getvalue()
