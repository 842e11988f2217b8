"""How far ``furniplan plan --timeout T`` overruns T, on generated hard cases.

Each (case, timeout) runs ``furniplan plan CASE --units mm --timeout T`` (both
arms) in a fresh process; "wall" is measured from just before the process is
started to its exit, so it includes the interpreter's start and the imports,
as a user would time it. overrun = wall - T (negative: it answered early, with
a plan or a refusal); bound = max(1 s, 5 % of T), the most docs/usage.md
says the command overruns.

Cases (written into a temporary folder):

- ``bookshelf-92``: 92 panels 6 mm thick (8 columns, 80 shelves, a back);
- ``thin-37``: 37 panels 6 mm thick and 100 mm deep (4 columns, 30 shelves);
- ``open-6k``: a 6-part bookshelf whose back panel is a ~6,000-triangle mesh
  with a hole in it (not watertight).

Run: ``.venv/bin/python bench/deadlines.py [--timeouts 5 10 30] [--only CASE ...]``.
Writes ``bench/results/deadlines.csv``.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh
from trimesh.exchange.stl import export_stl

from furniplan.models import write_model

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
EXIT = {0: "plan", 1: "input", 2: "no plan", 3: "timeout", 130: "interrupted"}


def bound_s(timeout_s: float) -> float:
    return max(1.0, 0.05 * timeout_s)


def _bookshelf_92(folder: Path) -> None:
    write_model("bookshelf", folder, columns=8, shelves=80, thickness=6.0, back=1,
                width=800.0, height=800.0)  # fmt: skip


def _thin_37(folder: Path) -> None:
    write_model("bookshelf", folder, columns=4, shelves=30, thickness=6.0, depth=100.0,
                height=600.0)  # fmt: skip


def _grid_box(extents: np.ndarray, triangles: int) -> trimesh.Trimesh:
    """A closed box of about ``triangles`` triangles, each face a regular grid."""
    pair_area = extents[0] * extents[1] + extents[0] * extents[2] + extents[1] * extents[2]
    steps = np.maximum(1, np.round(extents * np.sqrt(triangles / (4.0 * pair_area)))).astype(int)
    grids = []
    for axis in range(3):
        u, v = [k for k in range(3) if k != axis]
        for side in (-1.0, 1.0):
            gu = np.linspace(-extents[u] / 2, extents[u] / 2, steps[u] + 1)
            gv = np.linspace(-extents[v] / 2, extents[v] / 2, steps[v] + 1)
            uu, vv = np.meshgrid(gu, gv, indexing="ij")
            pts = np.zeros((*uu.shape, 3))
            pts[..., axis], pts[..., u], pts[..., v] = side * extents[axis] / 2, uu, vv
            a, b, c, d = pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]
            tri = np.concatenate([np.stack([a, b, c], 2), np.stack([a, c, d], 2)]).reshape(-1, 3, 3)
            n = np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])
            grids.append(tri if n[axis] * side > 0 else tri[:, ::-1])
    return trimesh.Trimesh(**trimesh.triangles.to_kwargs(np.concatenate(grids)))


def _open_6k(folder: Path) -> None:
    write_model("bookshelf", folder, back=1)
    back = trimesh.load_mesh(folder / "back.stl")
    lo, hi = back.bounds
    dense = _grid_box(hi - lo, 6000)
    dense.apply_translation((lo + hi) / 2)
    # A hole: drop the triangles of a small patch on the rear face.
    rear = dense.triangles_center[:, 1] > hi[1] - 1e-6
    near = np.linalg.norm(dense.triangles_center[:, [0, 2]] - ((lo + hi) / 2)[[0, 2]], axis=1)
    keep = ~(rear & (near < 15.0))
    dense.update_faces(keep)
    assert not dense.is_watertight
    (folder / "back.stl").write_bytes(export_stl(dense))


CASES: dict[str, Callable[[Path], None]] = {
    "bookshelf-92": _bookshelf_92,
    "thin-37": _thin_37,
    "open-6k": _open_6k,
}


def run(folder: Path, timeout_s: float) -> tuple[float, int]:
    cmd = [sys.executable, "-m", "furniplan.cli", "plan", str(folder), "--units", "mm",
           "--timeout", f"{timeout_s:g}", "--quiet"]  # fmt: skip
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s * 10 + 60, cwd=ROOT)
    wall = time.monotonic() - t0
    if r.returncode not in EXIT:
        print(r.stderr[-2000:], file=sys.stderr)
    return wall, r.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeouts", type=float, nargs="+", default=[5.0, 10.0, 30.0])
    ap.add_argument("--only", nargs="+", choices=list(CASES), default=list(CASES))
    args = ap.parse_args()
    rows = []
    header = ("case", "--timeout", "wall s", "overrun s", "bound s", "kept", "exit")
    print(" | ".join(header))
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.only:
            folder = Path(tmp) / name
            CASES[name](folder)
            for t in args.timeouts:
                wall, code = run(folder, t)
                over = wall - t
                row = (name, f"{t:g}", f"{wall:.2f}", f"{over:+.2f}", f"{bound_s(t):.2f}",
                       "yes" if over <= bound_s(t) else "NO",
                       f"{code} ({EXIT.get(code, 'error')})")  # fmt: skip
                rows.append(row)
                print(" | ".join(row), flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "deadlines.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return 0 if all(r[5] == "yes" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
