"""The bad-input corpus: broken or suspicious blueprints, written into a folder.

    python tests/make_bad_inputs.py OUT_DIR [CASE ...]

Each case is a sub-folder of OUT_DIR holding one blueprint (a folder of STL
files, millimetres unless the case says otherwise). ``CASES`` maps a case name
to its writer; ``write_case(name, out_dir)`` writes one and returns the path to
give to ``furniplan``. Nothing here is committed: tests write into tmp dirs.

The good parts are a small two-panel assembly: a 400 x 300 x 20 mm base with
a 400 x 20 x 200 mm back standing on it, so a case breaks exactly one thing.
"""

from __future__ import annotations

import struct
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

BASE = ((400.0, 300.0, 20.0), (0.0, 0.0, 10.0))  # (extents, centre), mm
BACK = ((400.0, 20.0, 200.0), (0.0, 140.0, 120.0))  # stands on BASE at its back edge
MILLION = 1_000_000


def box(extents, centre) -> trimesh.Trimesh:
    """An axis-aligned box of ``extents`` (3,) centred at ``centre`` (3,)."""
    return trimesh.creation.box(extents=extents).apply_translation(centre)


def binary_stl(path: Path, triangles: np.ndarray) -> Path:
    """Write (n, 3, 3) triangles as a binary STL (normals left zero, as many exporters do)."""
    records = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = triangles
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(triangles)) + records.tobytes())
    return path


def _folder(out_dir: Path, name: str) -> Path:
    folder = out_dir / name
    folder.mkdir(parents=True, exist_ok=False)
    return folder


def _good_parts(folder: Path, scale: float = 1.0) -> None:
    for name, (extents, centre) in (("base", BASE), ("back", BACK)):
        mesh = box(extents, centre)
        mesh.apply_scale(scale)
        binary_stl(folder / f"{name}.stl", mesh.triangles)


def empty_folder(out_dir: Path) -> Path:
    return _folder(out_dir, "empty_folder")


def non_mesh_files(out_dir: Path) -> Path:
    folder = _folder(out_dir, "non_mesh_files")
    (folder / "readme.txt").write_text("assembly instructions\n")
    (folder / "drawing.pdf").write_bytes(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
    (folder / "photo.jpg").write_bytes(b"\xff\xd8\xff\xe0" + bytes(64))
    return folder


def truncated_binary_stl(out_dir: Path) -> Path:
    folder = _folder(out_dir, "truncated_binary_stl")
    _good_parts(folder)
    path = folder / "back.stl"
    path.write_bytes(path.read_bytes()[:-30])
    return folder


def ascii_syntax_error(out_dir: Path) -> Path:
    folder = _folder(out_dir, "ascii_syntax_error")
    _good_parts(folder)
    text = trimesh.exchange.stl.export_stl_ascii(box(*BACK))
    lines = text.splitlines()
    # Line 10 is the second facet's "outer loop"; a typo there.
    lines[9] = lines[9].replace("outer loop", "outer lop")
    (folder / "back.stl").write_text("\n".join(lines) + "\n")
    return folder


def nan_coordinates(out_dir: Path) -> Path:
    folder = _folder(out_dir, "nan_coordinates")
    _good_parts(folder)
    triangles = box(*BACK).triangles.copy()
    triangles[5, 2, 0] = np.nan
    binary_stl(folder / "back.stl", triangles)
    return folder


def zero_area_faces(out_dir: Path) -> Path:
    """Recoverable: three zero-area triangles (two collapsed, one a sliver) among good ones."""
    folder = _folder(out_dir, "zero_area_faces")
    _good_parts(folder)
    good = box(*BACK).triangles
    p = good[0, 0]
    bad = np.array([[p, p, p], [p, p, good[0, 1]], [p, (p + good[0, 1]) / 2.0, good[0, 1]]])
    binary_stl(folder / "back.stl", np.concatenate([good, bad]))
    return folder


def single_triangle(out_dir: Path) -> Path:
    folder = _folder(out_dir, "single_triangle")
    _good_parts(folder)
    binary_stl(
        folder / "flap.stl", np.array([[[-200.0, -150.0, 20.0], [200.0, -150.0, 20.0], [0, 0, 80]]])
    )
    return folder


def inverted_normals(out_dir: Path) -> Path:
    """Recoverable: the back panel is wound inside out (negative volume)."""
    folder = _folder(out_dir, "inverted_normals")
    _good_parts(folder)
    mesh = box(*BACK)
    mesh.invert()
    binary_stl(folder / "back.stl", mesh.triangles)
    return folder


def _dense_grid_box(extents, centre, triangles: int) -> np.ndarray:
    """A closed box of about ``triangles`` triangles, each face a regular grid: (n, 3, 3).

    Every axis has one division count, shared by the faces along it, so grid
    vertices meet at the edges and the mesh is watertight.
    """
    e = np.asarray(extents, dtype=float)
    pair_area = e[0] * e[1] + e[0] * e[2] + e[1] * e[2]
    steps = np.maximum(1, np.round(e * np.sqrt(triangles / (4.0 * pair_area)))).astype(int)
    out = []
    for axis in range(3):
        u, v = [k for k in range(3) if k != axis]
        gu = np.linspace(-e[u] / 2, e[u] / 2, steps[u] + 1)
        gv = np.linspace(-e[v] / 2, e[v] / 2, steps[v] + 1)
        for side in (-1.0, 1.0):
            pts = np.zeros((len(gu), len(gv), 3))
            pts[..., axis] = side * e[axis] / 2
            pts[..., u], pts[..., v] = np.meshgrid(gu, gv, indexing="ij")
            a, b, c, d = pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]
            tri = np.concatenate(
                [
                    np.stack([a, b, c], axis=2).reshape(-1, 3, 3),
                    np.stack([a, c, d], axis=2).reshape(-1, 3, 3),
                ]
            )
            normal = np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])
            out.append(tri if normal[axis] * side > 0 else tri[:, ::-1])
    return np.concatenate(out) + np.asarray(centre, dtype=float)


def million_triangles(out_dir: Path) -> Path:
    """The back panel as a finely tessellated mesh of about 1,000,000 triangles (40 MB)."""
    folder = _folder(out_dir, "million_triangles")
    _good_parts(folder)
    binary_stl(folder / "back.stl", _dense_grid_box(*BACK, triangles=MILLION))
    return folder


def thousand_times_too_large(out_dir: Path) -> Path:
    """Millimetre geometry times 1000 (as if exported in micrometres), read as --units mm."""
    folder = _folder(out_dir, "thousand_times_too_large")
    _good_parts(folder, scale=1000.0)
    return folder


def same_part_twice(out_dir: Path) -> Path:
    folder = _folder(out_dir, "same_part_twice")
    _good_parts(folder)
    (folder / "back_copy.stl").write_bytes((folder / "back.stl").read_bytes())
    return folder


def part_inside_another(out_dir: Path) -> Path:
    folder = _folder(out_dir, "part_inside_another")
    _good_parts(folder)
    binary_stl(folder / "dowel.stl", box((30.0, 8.0, 8.0), (0.0, 0.0, 10.0)).triangles)
    return folder


def two_separate_pieces(out_dir: Path) -> Path:
    folder = _folder(out_dir, "two_separate_pieces")
    _good_parts(folder)
    for name, (extents, centre) in (("base", BASE), ("back", BACK)):
        moved = box(extents, np.asarray(centre) + (1000.0, 0.0, 0.0))
        binary_stl(folder / f"far_{name}.stl", moved.triangles)
    return folder


CASES: dict[str, Callable[[Path], Path]] = {
    f.__name__: f
    for f in (
        empty_folder,
        non_mesh_files,
        truncated_binary_stl,
        ascii_syntax_error,
        nan_coordinates,
        zero_area_faces,
        single_triangle,
        inverted_normals,
        million_triangles,
        thousand_times_too_large,
        same_part_twice,
        part_inside_another,
        two_separate_pieces,
    )
}


def write_case(name: str, out_dir: Path) -> Path:
    """Write case ``name`` into ``out_dir``; returns the blueprint path to load."""
    if name not in CASES:
        raise KeyError(f"unknown case {name!r}; cases are: {', '.join(CASES)}")
    return CASES[name](Path(out_dir))


def write_all(out_dir: Path, names: list[str] | None = None) -> dict[str, Path]:
    """Write the named cases (default: all) into ``out_dir``; case name -> blueprint path."""
    return {n: write_case(n, out_dir) for n in (names or list(CASES))}


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(f"usage: {sys.argv[0]} OUT_DIR [CASE ...]; cases: {', '.join(CASES)}")
    for case, path in write_all(Path(sys.argv[1]), sys.argv[2:] or None).items():
        print(f"{case}: {path}")
