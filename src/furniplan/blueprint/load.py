"""``load_assembly``: blueprint files to an ``Assembly`` in the paper's world frame.

Three inputs are understood:

- a folder of mesh files (STL, OBJ, PLY, GLB, glTF, 3MF, OFF), one part each,
  already at the assembled pose; part names are the file stems;
- a folder of meshes plus an ASAP ``config.json`` giving each part's pose (then
  "CAD coordinates" are those of the manifest, with every mesh moved to its pose);
- a single mesh file: one part per body (scene node, OBJ object, STL solid),
  or per connected piece when it holds a single body.

Nothing is written while loading.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from furniplan import deadline, phase_clock
from furniplan.blueprint.frame import check_up, world_from_cad
from furniplan.blueprint.manifest import MANIFEST_NAME, read_manifest
from furniplan.blueprint.read import MESH_EXTENSIONS, Body, is_mesh_file, read_bodies
from furniplan.blueprint.stl import binary_triangle_count
from furniplan.blueprint.units import (
    UNIT_SCALES_M,
    check_scale,
    check_units,
    guess_units,
    size_warning,
)
from furniplan.blueprint.validate import (
    check_mesh,
    check_overlapping_parts,
    check_triangle_count,
    check_unique_names,
)
from furniplan.config import Tolerances
from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.build import build_part
from furniplan.geometry.part import Part


@dataclass(frozen=True, eq=False)
class _CadPart:
    """A part's checked mesh in file coordinates and units, before the world frame."""

    name: str
    source: Path
    mesh: trimesh.Trimesh


@phase_clock.timed("load")
def load_assembly(
    path: str | Path,
    units: str = "auto",
    up: str = "z",
    tolerances: Tolerances = Tolerances(),  # noqa: B008 - frozen, safe as a default
    scale: float = 1.0,
) -> Assembly:
    """Load the blueprint at ``path`` (folder or single mesh file) into an ``Assembly``.

    units: "mm", "cm", "m" or "auto" (guessed from the size; the guess is a warning).
    up: the file's up axis, "z", "y" or "x"; it becomes the world's +z.
    scale: how many times the furniture is larger than the files say (``--scale``):
        a model drawn smaller than the real piece is planned at its real size.

    Raises ``BlueprintError`` (naming the file or part and what to do) for any
    input that cannot be planned with.
    """
    check_units(units)
    check_up(up)
    check_scale(scale)
    path = Path(path)
    warnings: list[str] = []
    if not path.exists():
        raise BlueprintError(
            f"{path}: no such file or folder. Give a folder of STL files (one per part) "
            "or a single mesh file."
        )
    if path.is_dir():
        if (path / MANIFEST_NAME).is_file():
            cad_parts = _manifest_parts(path, warnings)
        else:
            cad_parts = _folder_parts(path, warnings)
    elif path.suffix.lower() in MESH_EXTENSIONS:
        cad_parts = _file_parts(path, warnings)
    else:
        raise BlueprintError(
            f"{path}: not a mesh file (extension {path.suffix or 'none'!r}). "
            f"Readable extensions: {', '.join(MESH_EXTENSIONS)}; or give a folder of them."
        )
    check_unique_names([p.name for p in cad_parts], [p.source for p in cad_parts])
    # Every format, as read (binary STL folders were checked from their headers already).
    check_triangle_count([(p.name, p.source, len(p.mesh.faces)) for p in cad_parts])

    points = np.concatenate([p.mesh.vertices for p in cad_parts])
    largest = float(np.ptp(points, axis=0).max())
    if units == "auto":
        units = guess_units(largest)  # the files' unit: before the scale
        warnings.append(
            f"units: guessed {units!r} from the largest dimension {largest:.4g} "
            "(use --units to override)"
        )
    # Even the best guess may leave the assembly far from furniture size.
    if (note := size_warning(units, largest * scale)) is not None:
        warnings.append(note)
    T_world_cad = world_from_cad(points, UNIT_SCALES_M[units] * scale, up)

    parts: list[Part] = []
    for cad in sorted(cad_parts, key=lambda p: p.name):
        deadline.check(f"{len(parts)} of {len(cad_parts)} parts measured")
        world = cad.mesh.copy()
        world.apply_transform(T_world_cad)
        part = build_part(cad.name, str(cad.source), world, tolerances)
        if (note := _watertight_warning(part, tolerances.open_shell_m)) is not None:
            warnings.append(note)
        parts.append(part)
    check_overlapping_parts(parts)
    return Assembly(
        name=path.stem if path.is_file() else path.name,
        source=str(path),
        parts=tuple(parts),
        T_world_cad=T_world_cad,
        units=units,
        warnings=tuple(warnings),
        scale=scale,
    )


def _watertight_warning(part: Part, shell_m: float) -> str | None:
    """What the loader did with a mesh that was not closed, naming its holes."""
    how = {
        "repaired mesh": "the repaired mesh (vertices merged, holes filled)",
        "shell": f"the shell (its surface, {shell_m * 1e3:g} mm thick)",
        "convex hull": "its convex hull (larger than the part if it is not convex)",
    }.get(part.volume_method)
    if how is None:
        return None
    text = f"part {part.name!r} ({part.source}): mesh is not watertight; "
    fanned = [h for h in part.holes if h.closed == "fan"]
    left = [h for h in part.holes if h.closed != "fan"]
    if fanned:
        text += f"{len(fanned)} small hole(s) closed; "
    if left:
        edges = sum(h.edges for h in left)
        where = "; ".join(h.describe() for h in sorted(left, key=lambda h: -h.span_m)[:3])
        more = f" and {len(left) - 3} more" if len(left) > 3 else ""
        collides = {
            "shell": "it collides as a shell: its surface and the surface "
            f"{shell_m * 1e3:g} mm inwards (every check, planner and validator)",
            "hull": "its surface is convex: it collides as its convex hull, which closes it",
            "non-manifold": "it is not a manifold (an edge of three or more triangles), so "
            "no shell can be made: it collides as its convex hull, which may fill space "
            "the part does not (every check, planner and validator)",
        }[left[0].closed]
        text += (
            f"it stays open at {len(left)} hole(s), {edges} open edges: {where}{more}; "
            f"{collides}; close the holes in CAD for exact checks; "
        )
    return text + f"volume and centroid taken from {how}"


def _checked(name: str, source: Path, mesh: trimesh.Trimesh, warnings: list[str]) -> _CadPart:
    clean, notes = check_mesh(mesh, f"part {name!r} ({source})")
    warnings.extend(notes)
    return _CadPart(name, source, clean)


def _whole(bodies: tuple[Body, ...]) -> trimesh.Trimesh:
    """All bodies of a file as one mesh."""
    meshes = [b.mesh for b in bodies if len(b.mesh.faces)]
    if len(meshes) == 1:
        return meshes[0]
    merged = trimesh.util.concatenate(meshes)
    assert isinstance(merged, trimesh.Trimesh)
    return merged


def _mesh_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if is_mesh_file(p))
    if not files:
        held = sorted(p.name + ("/" if p.is_dir() else "") for p in folder.iterdir())
        shown = ", ".join(held[:8]) + (f", ... ({len(held)} entries)" if len(held) > 8 else "")
        raise BlueprintError(
            f"{folder}: the folder holds no mesh files (it holds: {shown or 'nothing'}). "
            f"Readable extensions: {', '.join(MESH_EXTENSIONS)}."
        )
    return files


def _check_stl_headers(files: list[Path]) -> None:
    """The triangle limit from binary STL headers, before any mesh is read."""
    counts = [(f.stem, f, binary_triangle_count(f) or 0) for f in files]
    check_triangle_count(counts)


def _folder_parts(folder: Path, warnings: list[str]) -> list[_CadPart]:
    files = _mesh_files(folder)
    check_unique_names([f.stem for f in files], files)
    _check_stl_headers(files)
    parts = []
    for k, f in enumerate(files):
        deadline.check(f"{k} of {len(files)} mesh files read")
        parts.append(_checked(f.stem, f, _whole(read_bodies(f)), warnings))
    return parts


def _manifest_parts(folder: Path, warnings: list[str]) -> list[_CadPart]:
    manifest = folder / MANIFEST_NAME
    poses = read_manifest(manifest)
    files = _mesh_files(folder)
    check_unique_names([f.stem for f in files], files)
    _check_stl_headers([f for f in files if f.stem in poses])
    by_stem = {f.stem: f for f in files}
    parts = []
    for part_id, T in poses.items():
        file = by_stem.get(part_id)
        if file is None:
            raise BlueprintError(
                f"{manifest}: names part {part_id!r} but the folder has no mesh "
                f"{part_id}.obj (or another extension: {', '.join(MESH_EXTENSIONS)}). "
                f"Mesh files present: {', '.join(f.name for f in files)}."
            )
        part = _checked(part_id, file, _whole(read_bodies(file)), warnings)
        part.mesh.apply_transform(T)
        parts.append(part)
    unused = sorted(set(by_stem) - set(poses))
    if unused:
        warnings.append(
            f"{manifest}: ignored mesh files the manifest does not name: "
            + ", ".join(by_stem[s].name for s in unused)
        )
    return parts


def _file_parts(file: Path, warnings: list[str]) -> list[_CadPart]:
    bodies = read_bodies(file)
    if len(bodies) > 1:
        names = [b.name.strip() for b in bodies]
        width = len(str(len(bodies) - 1))
        if len(set(names)) < len(names) or not all(names):
            names = [f"{file.stem}_{i:0{width}d}" for i in range(len(bodies))]
        return [_checked(n, file, b.mesh, warnings) for n, b in zip(names, bodies, strict=True)]
    whole = _checked(file.stem, file, bodies[0].mesh, warnings)
    pieces = whole.mesh.split(only_watertight=False)
    if len(pieces) <= 1:
        return [whole]
    width = len(str(len(pieces) - 1))
    return [_CadPart(f"{file.stem}_{i:0{width}d}", file, m) for i, m in enumerate(pieces)]
