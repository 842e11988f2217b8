"""Finding the assemblies a batch plans, and giving each a unique output name.

An assembly is a folder holding mesh files or an ASAP ``config.json``, or a
single mesh file. Any other folder is searched for assemblies below it.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from furniplan.blueprint.manifest import MANIFEST_NAME
from furniplan.blueprint.read import MESH_EXTENSIONS, is_mesh_file
from furniplan.errors import BlueprintError

ASAP_UNITS = "cm"  # ASAP and Assemble-Them-All manifests are in centimetres


@dataclass(frozen=True)
class Job:
    """One assembly of a batch.

    name: its output folder's name, unique within the batch.
    path: the assembly folder (or mesh file), resolved.
    units: the units to load it in ("auto" resolved to "cm" for ASAP folders).
    """

    name: str
    path: Path
    units: str


def is_assembly_folder(folder: Path) -> bool:
    """Whether ``folder`` holds mesh files or an ASAP manifest."""
    if (folder / MANIFEST_NAME).is_file():
        return True
    return any(is_mesh_file(p) for p in folder.iterdir())


def find_assemblies(paths: list[Path]) -> list[Path]:
    """The assemblies in ``paths``, in the order given, each folder's contents sorted.

    Raises ``BlueprintError`` when a path does not exist or holds no assembly.
    """
    found: list[Path] = []
    for path in paths:
        path = Path(path)
        if not path.exists():
            raise BlueprintError(f"{path}: no such file or folder; give assembly folders")
        below = _below(path.resolve())
        if not below:
            raise BlueprintError(
                f"{path}: no assembly found (a folder of mesh files "
                f"{', '.join(MESH_EXTENSIONS)}, or one holding {MANIFEST_NAME}, "
                "or a folder of them)"
            )
        found.extend(p for p in below if p not in found)
    return found


def _below(path: Path) -> list[Path]:
    if path.is_file():
        return [path] if is_mesh_file(path) else []
    if is_assembly_folder(path):
        return [path]
    subs = sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
    return [a for sub in subs for a in _below(sub)]


def make_jobs(assemblies: list[Path], units: str = "auto") -> list[Job]:
    """One ``Job`` per assembly; a name shared by several gets a hash of its path appended.

    The suffix depends on the path alone, so a name stays the same across runs
    (which resuming relies on).
    """
    counts = Counter(_stem(p) for p in assemblies)
    jobs = []
    for p in assemblies:
        name = _stem(p)
        if counts[name] > 1:
            name += "-" + hashlib.sha1(str(p).encode()).hexdigest()[:8]
        asap = p.is_dir() and (p / MANIFEST_NAME).is_file()
        jobs.append(Job(name, p, ASAP_UNITS if units == "auto" and asap else units))
    return jobs


def _stem(p: Path) -> str:
    return p.name if p.is_dir() else p.stem
