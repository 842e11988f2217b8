"""Drawing part meshes in perspective into plain matplotlib axes (headless: figures
render with Agg).

A ``View`` is the camera of matplotlib's 3D axes as the figures set them up (the
box [lo, hi] seen from elevation 24°, azimuth −58°, equal scale, zoom 1.25, its
default perspective), its projection computed here: the meshes' faces are
projected once, sorted far to near (painter's order, across parts) and drawn as
one 2D ``PolyCollection``, their sharp edges over them, as the 3D axes drew them.
A 3D axes builds and lays out three axes of ticks even when hidden, which took
most of a storyboard's time; the picture is the same parts, poses and tools.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import trimesh
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from numpy.typing import NDArray

_LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
ELEVATION_DEG = 24.0
AZIMUTH_DEG = -58.0
ZOOM = 1.25
# matplotlib's 3D camera: the box scaled to this size (its scale tuned to its older
# look, times the zoom), seen from this far, in these view limits.
_BOX = 1.8294640721620434 * 25 / 24 * ZOOM / np.sqrt(3.0)
_DIST = 10.0
_LIMITS = ((-0.95 / _DIST, 0.9 / _DIST), (-0.95 / _DIST, 0.9 / _DIST))


@dataclass(frozen=True, eq=False)
class Drawn:
    """One part to draw: mesh (part frame), pose (4, 4), RGB colour and opacity."""

    mesh: trimesh.Trimesh
    T_world_part: NDArray[np.float64]
    colour: tuple[float, float, float]
    alpha: float = 1.0


@dataclass(frozen=True, eq=False)
class View:
    """The camera on the box ``lo``..``hi`` (world, metres): ``project`` takes (..., 3)
    world points to (..., 2) drawing coordinates and a depth (larger: farther)."""

    M: NDArray[np.float64]  # (4, 4): world → clip coordinates

    def project(self, points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[Any]]:
        p = np.asarray(points, dtype=float)
        h = p @ self.M[:3, :3].T + self.M[:3, 3]
        w = p @ self.M[3, :3] + self.M[3, 3]
        return h[..., :2] / w[..., None], h[..., 2] / w

    def xy(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(..., 2) drawing coordinates of (..., 3) world points."""
        return self.project(points)[0]


def frame_view(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> View:
    """The view of equal scale around the box [lo, hi] (3,), as ``frame_axes`` frames it."""
    centre, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1e-3) * 1.05
    z0 = max(centre[2] - half, lo[2] - 0.01)
    lows = np.array([centre[0] - half, centre[1] - half, z0])
    size = 2 * half
    world = np.eye(4)
    world[:3, :3] *= _BOX / size
    world[:3, 3] = -lows * _BOX / size
    e, a = np.radians(ELEVATION_DEG), np.radians(AZIMUTH_DEG)
    ps = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    middle = np.full(3, 0.5 * _BOX)
    eye = middle + _DIST * ps
    w = ps
    u = np.cross([0.0, 0.0, 1.0], w)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    view = np.eye(4)
    view[:3, :3] = [u, v, w]
    view[:3, 3] = -view[:3, :3] @ eye
    # Perspective at focal length 1, near and far planes at ∓ the distance.
    persp = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0, -_DIST], [0, 0, -1.0, 0]])
    return View(persp @ view @ world)


def draw_parts(ax: Any, view: View, items: list[Drawn], edges: bool = True) -> None:
    """Draw parts flat-shaded, with their sharp edges over them, their faces sorted
    across parts, far to near."""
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
        if edges:
            sharp = it.mesh.face_adjacency_edges[it.mesh.face_adjacency_angles > np.radians(20)]
            lines.append(v[sharp])
            edge_colours.append(np.tile([0.1, 0.1, 0.1, 0.6 * it.alpha], (len(sharp), 1)))
    xy, depth = view.project(np.concatenate(polys))
    order = np.argsort(-depth.mean(axis=1), kind="stable")
    # As one (n, 3, 2) array: matplotlib's fast path for polygons of one size.
    faces: Any = xy[order]
    ax.add_collection(
        PolyCollection(faces, facecolors=np.concatenate(colours)[order], linewidths=0, zorder=1),
        autolim=False,
    )
    if edges:
        ax.add_collection(
            LineCollection(
                cast(Any, view.xy(np.concatenate(lines))),
                colors=np.concatenate(edge_colours),
                linewidths=0.6,
                zorder=2,
            ),
            autolim=False,
        )


def frame_axes(ax: Any) -> None:
    """The view's limits on ``ax`` (a square box in the panel), no axis clutter."""
    ax.set_xlim(*_LIMITS[0])
    ax.set_ylim(*_LIMITS[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()


def png_bytes(fig: Figure, dpi: int = 110, metadata: dict[str, str] | None = None) -> bytes:
    """The figure as PNG; ``metadata`` become PNG text chunks (the plan id)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="white", metadata=metadata)
    return buf.getvalue()
