"""Hand-made test assemblies built from trimesh solids (metres, z up, on the floor).

Each function returns an ``Assembly`` whose parts are made by
``furniplan.geometry.build.build_part``, the loader's own part builder, so the
parts carry the same derived data as loaded ones.
"""

from __future__ import annotations

import numpy as np
import trimesh

from furniplan.config import Tolerances
from furniplan.geometry import Assembly, build_part


def box(extents, centre) -> trimesh.Trimesh:
    """An axis-aligned box of ``extents`` (3,) centred at ``centre`` (3,), metres."""
    return trimesh.creation.box(extents=extents).apply_translation(centre)


def box_between(lo, hi) -> trimesh.Trimesh:
    """The axis-aligned box with corners ``lo`` and ``hi`` (3,), metres."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return box(hi - lo, (lo + hi) / 2.0)


def union(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    return trimesh.boolean.union(list(meshes), engine="manifold")


def difference(a: trimesh.Trimesh, *cut: trimesh.Trimesh) -> trimesh.Trimesh:
    return trimesh.boolean.difference([a, *cut], engine="manifold")


def assembly_in_place(meshes: dict[str, trimesh.Trimesh]) -> Assembly:
    """An assembly of world-frame ``meshes`` (by part name), left where they are."""
    tol = Tolerances()
    parts = tuple(build_part(n, f"{n}.stl", meshes[n], tol) for n in sorted(meshes))
    return Assembly(name="t", source="t", parts=parts, T_world_cad=np.eye(4), units="m")


def assembly_from_meshes(
    name: str, meshes: dict[str, trimesh.Trimesh], tolerances: Tolerances | None = None
) -> Assembly:
    """An ``Assembly`` of world-frame ``meshes`` (by part name), moved to x = y = 0 on the floor."""
    tol = tolerances or Tolerances()
    bounds = np.array([m.bounds for m in meshes.values()])
    lo, hi = bounds[:, 0].min(axis=0), bounds[:, 1].max(axis=0)
    shift = np.array([-(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, -lo[2]])
    parts = tuple(
        build_part(n, f"{name}/{n}.stl", meshes[n].copy().apply_translation(shift), tol)
        for n in sorted(meshes)
    )
    return Assembly(name=name, source=name, parts=parts, T_world_cad=np.eye(4), units="m")


def _ring(width: float, height: float, bar: float, plane: str, centre) -> trimesh.Trimesh:
    """A square ring (four bars of square section ``bar``) in the ``"xz"`` or ``"yz"`` plane.

    ``centre`` is the ring's bounding-box centre; ``width`` runs along x (``"xz"``)
    or y (``"yz"``), ``height`` along z.
    """
    outer = np.array([width, bar, height]) if plane == "xz" else np.array([bar, width, height])
    hole = outer - 2.0 * bar
    hole[1 if plane == "xz" else 0] = 2.0 * bar
    return difference(box(outer, centre), box(hole, centre))


def chain_interlock() -> Assembly:
    """Three linked square rings, a chain: no part can ever leave (topologically linked).

    ``ring_a`` stands on the floor in the xz plane; ``ring_b`` (yz plane) hangs on
    ``ring_a``'s top bar and rests on its bottom bar; ``ring_c`` (xz plane, on the
    floor) is linked through ``ring_b``'s bottom bar. a-b and b-c touch.
    """
    t = 0.02
    return assembly_from_meshes(
        "chain",
        {
            "ring_a": _ring(0.30, 0.30, t, "xz", (0.0, 0.0, 0.15)),
            "ring_b": _ring(0.30, 0.30, t, "yz", (0.0, 0.0, 0.17)),
            "ring_c": _ring(0.20, 0.18, t, "xz", (0.0, 0.075, 0.09)),
        },
    )


def sealed_in_box() -> Assembly:
    """A block inside a closed hollow box: proven stuck (it lies in a closed cavity)."""
    shell = difference(
        box((0.30, 0.30, 0.30), (0.0, 0.0, 0.15)),
        box((0.26, 0.26, 0.26), (0.0, 0.0, 0.15)),
    )
    block = box((0.10, 0.10, 0.10), (0.0, 0.0, 0.07))
    return assembly_from_meshes("sealed", {"shell": shell, "block": block})


def block_behind_window() -> Assembly:
    """A block on the floor of a hollow box whose one opening, a window, is high in the
    +x wall: the block leaves only by lifting, then moving out through it, a path no
    straight line or slide gives (a sampled one must find it)."""
    shell = difference(
        box((0.30, 0.30, 0.30), (0.0, 0.0, 0.15)),
        box((0.26, 0.26, 0.26), (0.0, 0.0, 0.15)),
        box_between((0.12, -0.11, 0.14), (0.16, 0.11, 0.275)),
    )
    block = box((0.10, 0.10, 0.10), (0.0, 0.0, 0.07))
    return assembly_from_meshes("window", {"shell": shell, "block": block})


def six_panel_box_with_block(thickness: float = 0.018) -> Assembly:
    """A closed box of six panels with a block resting inside on the bottom panel.

    The block can leave only after a panel that encloses it has gone.
    """
    s, t = 0.30, thickness
    h = s / 2.0
    panels = {
        "bottom": box_between((-h, -h, 0.0), (h, h, t)),
        "top": box_between((-h, -h, s - t), (h, h, s)),
        "left": box_between((-h, -h, t), (-h + t, h, s - t)),
        "right": box_between((h - t, -h, t), (h, h, s - t)),
        "front": box_between((-h + t, -h, t), (h - t, -h + t, s - t)),
        "back": box_between((-h + t, h - t, t), (h - t, h, s - t)),
        "block": box_between((-0.05, -0.05, t), (0.05, 0.05, t + 0.1)),
    }
    return assembly_from_meshes("boxed_block", panels)


def peg_in_u() -> Assembly:
    """A peg standing in the slot of a U-shaped block (one non-convex part), touching its floor.

    The slot runs along y and is open at both ends and at the top, with 1 mm
    clearance on each side of the peg.
    """
    u = difference(
        box_between((-0.10, -0.05, 0.0), (0.10, 0.05, 0.10)),
        box_between((-0.031, -0.06, 0.03), (0.031, 0.06, 0.11)),
    )
    peg = box_between((-0.03, -0.03, 0.03), (0.03, 0.03, 0.20))
    return assembly_from_meshes("peg_in_u", {"u": u, "peg": peg})


def box_stack(seed: int, columns: int = 3, max_height: int = 3) -> Assembly:
    """Columns of boxes side by side along x, each box on the one below, all touching.

    Bottom boxes fill their column's width so neighbouring columns touch; boxes
    above are narrower by a random amount (seeded) and centred. Box heights are
    random between 2 and 8 cm.
    """
    rng = np.random.default_rng(seed)
    meshes = {}
    x = 0.0
    for c in range(columns):
        width = float(rng.uniform(0.06, 0.15))
        depth = 0.10
        z = 0.0
        for level in range(int(rng.integers(1, max_height + 1))):
            w = width if level == 0 else width * float(rng.uniform(0.5, 1.0))
            height = float(rng.uniform(0.02, 0.08))
            meshes[f"c{c}_l{level}"] = box_between(
                (x + (width - w) / 2.0, 0.0, z), (x + (width + w) / 2.0, depth, z + height)
            )
            z += height
        x += width
    return assembly_from_meshes(f"stack_{seed}", meshes)


def box_wall(seed: int, rows: int = 3, bricks: int = 3) -> Assembly:
    """A running-bond brick wall: odd rows shifted by half a brick, every brick on those below.

    Brick length is seeded (10-20 cm), height 5 cm, depth 8 cm; odd rows hold
    one brick fewer so every brick rests on two below.
    """
    rng = np.random.default_rng(seed)
    length = float(rng.uniform(0.10, 0.20))
    height, depth = 0.05, 0.08
    meshes = {}
    for r in range(rows):
        shift = length / 2.0 if r % 2 else 0.0
        for b in range(bricks - (r % 2)):
            x = shift + b * length
            meshes[f"r{r}_b{b}"] = box_between(
                (x, 0.0, r * height), (x + length, depth, (r + 1) * height)
            )
    return assembly_from_meshes(f"wall_{seed}", meshes)
