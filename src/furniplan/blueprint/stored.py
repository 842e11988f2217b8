"""The loaded assembly kept on disk, named by what it was loaded from.

Loading a blueprint (reading, repairing and measuring each mesh) needs trimesh and
what it pulls in, which takes a replay (``furniplan validate``) longer than its
own work. The plan command keeps the assembly it loaded in furniplan's cache
(``cache_dir()/assembly``), in a file named by a hash of everything the loading
depends on: the files read (names and bytes), the units, up axis, scale and
tolerances asked for, and the loading code itself (every module of ``blueprint``
and ``geometry``, and trimesh's and NumPy's versions). Reading a plan back looks
there first and, on a hit, rebuilds the very ``Assembly`` the loader made, each
part's mesh a ``StoredMesh`` of the same arrays; anything else (no cache, a file
that does not read) is loaded afresh and kept for the next time.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from furniplan.blueprint.manifest import MANIFEST_NAME
from furniplan.blueprint.mesh_files import is_mesh_file
from furniplan.config import Tolerances
from furniplan.disk_cache import cache_dir, open_arrays, save_arrays
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.holes import Hole
from furniplan.geometry.part import Part, PlanarFace
from furniplan.geometry.stored_mesh import StoredMesh

FORMAT = 1
_CODE = ("blueprint", "geometry")  # the packages whose modules make an Assembly


def stored_assembly(
    path: Path,
    units: str,
    up: str,
    scale: float,
    tolerances: Tolerances = Tolerances(),  # noqa: B008
) -> Assembly | None:
    """The assembly ``load_assembly(path, units, up, tolerances, scale)`` made when it
    was kept (``store_assembly``), or None."""
    key = _key(Path(path), (units, up, scale, tolerances))
    if key is None:
        return None
    try:
        with open_arrays(_file(key)) as data:
            return _assembly(data, str(Path(path)))
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError):
        return None


def store_assembly(
    assembly: Assembly,
    path: Path,
    asked: tuple[str, str, float],
    tolerances: Tolerances = Tolerances(),  # noqa: B008
) -> None:
    """Keep ``assembly``, loaded from ``path`` with ``asked`` (units, up, scale) and
    ``tolerances``, for ``stored_assembly``; a cache that cannot be written is only
    not kept."""
    key = _key(Path(path), (*asked, tolerances))
    if key is None or _file(key).is_file():
        return
    save_arrays(_file(key), _arrays(assembly))


def _file(key: str) -> Path:
    return cache_dir() / "assembly" / f"{key}.npz"


def _inputs(path: Path) -> list[Path] | None:
    """The files loading ``path`` reads; None for inputs the key cannot cover (a
    glTF's buffers and images are files of their own)."""
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if is_mesh_file(p))
        if (path / MANIFEST_NAME).is_file():
            files.append(path / MANIFEST_NAME)
    elif path.is_file():
        files = [path]
    else:
        return None
    if not files or any(f.suffix.lower() == ".gltf" for f in files):
        return None
    return files


def _key(path: Path, asked: tuple[Any, ...]) -> str | None:
    files = _inputs(path)
    if files is None:
        return None
    where = os.path.realpath(path)  # the files, however the path to them is written
    h = hashlib.sha256(repr((FORMAT, where, asked, _code_version())).encode())
    try:
        for f in files:
            h.update(f.name.encode() + b"\0")
            h.update(f.read_bytes())
    except OSError:
        return None
    return h.hexdigest()


_VERSION: list[str] = []


def _code_version() -> str:
    """A hash of the loading code: its modules' sources, trimesh's and NumPy's versions."""
    if not _VERSION:
        root = Path(__file__).resolve().parents[1]
        h = hashlib.sha256()
        for package in _CODE:
            for f in sorted((root / package).glob("*.py")):
                h.update(f.name.encode() + f.read_bytes())
        for dist in ("trimesh", "numpy"):
            with contextlib.suppress(importlib.metadata.PackageNotFoundError):
                h.update(importlib.metadata.version(dist).encode())
        _VERSION.append(h.hexdigest())
    return _VERSION[0]


def _arrays(assembly: Assembly) -> dict[str, Any]:
    """The npz arrays of ``assembly``: its parts' arrays, and the rest as JSON."""
    arrays: dict[str, Any] = {"T_world_cad": np.asarray(assembly.T_world_cad, dtype=float)}
    parts = []
    for i, p in enumerate(assembly.parts):
        mesh = p.mesh
        arrays[f"v{i}"] = np.asarray(mesh.vertices, dtype=np.float64)
        arrays[f"f{i}"] = np.asarray(mesh.faces, dtype=np.int64)
        arrays[f"n{i}"] = np.asarray(mesh.face_normals, dtype=np.float64)
        arrays[f"T{i}"] = np.asarray(p.T_world_part, dtype=float)
        arrays[f"axes{i}"] = np.asarray(p.axes, dtype=float)
        faces = p.planar_faces
        arrays[f"pn{i}"] = np.array([f.normal for f in faces], dtype=float).reshape(-1, 3)
        arrays[f"pc{i}"] = np.array([f.centroid for f in faces], dtype=float).reshape(-1, 3)
        arrays[f"pa{i}"] = np.array([f.area_m2 for f in faces], dtype=float)
        arrays[f"pk{i}"] = np.array([len(f.outline) for f in faces], dtype=np.int64)
        outlines = [np.asarray(f.outline, dtype=float).reshape(-1, 3) for f in faces]
        arrays[f"po{i}"] = np.concatenate(outlines) if outlines else np.zeros((0, 3))
        parts.append({
            "name": p.name, "source": p.source, "volume_m3": p.volume_m3,
            "thickness_m": p.thickness_m, "watertight": p.watertight,
            "volume_method": p.volume_method, "closed": bool(mesh.is_watertight),
            "holes": [[h.edges, list(h.centre), h.span_m, h.closed] for h in p.holes],
        })  # fmt: skip
    meta = {
        "name": assembly.name,
        "source": assembly.source,
        "units": assembly.units,
        "warnings": list(assembly.warnings),
        "scale": assembly.scale,
        "parts": parts,
    }
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    return arrays


def _assembly(data: Any, source: str) -> Assembly:
    """The assembly of the npz ``data``, its paths written from ``source`` (the path
    given), as the loader writes them: the part files in it, the messages naming them."""
    meta = json.loads(bytes(data["meta"]).decode())
    was = meta["source"]

    def moved(text: str) -> str:
        return text if was == source else text.replace(was, source)

    parts = []
    for i, rec in enumerate(meta["parts"]):
        ends = np.cumsum(data[f"pk{i}"])
        outlines = np.split(data[f"po{i}"], ends[:-1]) if len(ends) else []
        faces = tuple(
            PlanarFace(n, float(a), c, o)
            for n, a, c, o in zip(data[f"pn{i}"], data[f"pa{i}"], data[f"pc{i}"], outlines,
                                  strict=True)
        )  # fmt: skip
        mesh = StoredMesh(data[f"v{i}"], data[f"f{i}"], data[f"n{i}"], rec["closed"])
        holes = tuple(Hole(int(e), (float(c[0]), float(c[1]), float(c[2])), float(s), str(k))
                      for e, c, s, k in rec["holes"])  # fmt: skip
        parts.append(Part(
            name=rec["name"], source=moved(rec["source"]), mesh=mesh,  # type: ignore[arg-type]
            T_world_part=data[f"T{i}"], volume_m3=float(rec["volume_m3"]),
            thickness_m=float(rec["thickness_m"]), axes=data[f"axes{i}"],
            planar_faces=faces, watertight=bool(rec["watertight"]),
            volume_method=rec["volume_method"], holes=holes,
        ))  # fmt: skip
    return Assembly(
        name=meta["name"],
        source=source,
        parts=tuple(parts),
        T_world_cad=data["T_world_cad"],
        units=meta["units"],
        warnings=tuple(moved(w) for w in meta["warnings"]),
        scale=float(meta["scale"]),
    )
