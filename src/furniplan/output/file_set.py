"""Writing a set of files into a folder so that the folder never mixes two sets.

Every file is first written under a temporary name (``.plan.json.<random>.part``);
only when all are written is the manifest (``.furniplan-outputs.json``: the set's
names and plan id) replaced and the files renamed into place, in one quick burst.
A run killed before that leaves the previous set whole (its stray ``.part``
files are swept by the next run). furniplan replaces or removes only files it
wrote: those the manifest lists, or, in a folder written before manifests, the
known output names beside a furniplan plan.json. A set of another kind (an
export) keeps its own manifest, so the two sets can share a folder; its names
may be relative paths below the folder (``meshes/leg.stl``).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from furniplan.errors import ConfigError

MANIFEST = ".furniplan-outputs.json"
EXPORT_MANIFEST = ".furniplan-export.json"


def _mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _inside(name: str) -> bool:
    """Whether ``name`` is a relative path below the folder (a crafted manifest's
    ``../x`` or ``/etc/x`` is nothing furniplan wrote)."""
    parts = name.split("/")
    return bool(name) and all(p not in ("", ".", "..") for p in parts) and "\\" not in name


def owned(out_dir: Path, names: Sequence[str], manifest: str = MANIFEST) -> set[str]:
    """The files in ``out_dir`` furniplan wrote (and so may replace), by ``manifest``."""
    try:
        listed = json.loads((out_dir / manifest).read_text())["files"]
        return {n for n in listed if isinstance(n, str) and _inside(n)}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    if manifest != MANIFEST:
        return set()
    try:  # a folder from before manifests: its plan.json says whose the set is
        head = (out_dir / "plan.json").read_bytes()[:200]
    except OSError:
        return set()
    return set(names) if b'"furniplan-plan"' in head else set()


def check_writable(out_dir: Path, names: Sequence[str], manifest: str = MANIFEST) -> None:
    """Raise ``ConfigError`` when ``out_dir`` holds a file of ``names`` furniplan did not write."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return
    ours = owned(out_dir, names, manifest)
    foreign = [n for n in names if (out_dir / n).exists() and n not in ours]
    foreign += [n for n in names if (out_dir / n).is_dir()]
    if foreign:
        raise ConfigError(
            f"--out {out_dir}: holds {', '.join(sorted(set(foreign)))}, which furniplan did "
            "not write; give another folder (furniplan never replaces files it did not write)"
        )


def write_set(
    out_dir: Path,
    files: dict[str, bytes],
    plan_id: str,
    names: Sequence[str],
    manifest: str = MANIFEST,
) -> None:
    """Put ``files`` (name → content) into ``out_dir`` as one set with id ``plan_id``.

    names: every name the set may have; those of an older set that ``files`` lacks
    (figures skipped this time) are removed with it, so no old file stays beside
    the new ones. Raises ``ConfigError`` when a name is taken by a file furniplan
    did not write; on any error the folder is as it was.
    """
    out_dir = Path(out_dir)
    check_writable(out_dir, names, manifest)
    created = _missing_dirs(out_dir, [*files, manifest])
    for d in created:
        d.mkdir()
    _sweep(out_dir, [*names, manifest])
    temps: dict[str, str] = {}
    try:
        for name, data in files.items():
            temps[name] = _temp(out_dir, name, data)
        listing = json.dumps({"plan_id": plan_id, "files": sorted(files)}, indent=1)
        temps[manifest] = _temp(out_dir, manifest, listing.encode())
    except BaseException:
        for tmp in temps.values():
            Path(tmp).unlink(missing_ok=True)
        for d in reversed(created):
            with contextlib.suppress(OSError):
                d.rmdir()
        raise
    # The burst: the manifest first, so a file renamed in is always one furniplan owns.
    os.replace(temps.pop(manifest), out_dir / manifest)
    for name, tmp in temps.items():
        os.replace(tmp, out_dir / name)
    for name in names:
        if name not in files:
            (out_dir / name).unlink(missing_ok=True)
            with contextlib.suppress(OSError):  # a folder of the old set left empty
                if "/" in name:
                    (out_dir / name).parent.rmdir()


def _missing_dirs(out_dir: Path, names: Sequence[str]) -> list[Path]:
    """The folders to create for ``names`` below ``out_dir``, outermost first."""
    wanted = {out_dir} | {(out_dir / n).parent for n in names}
    missing: set[Path] = set()
    for d in wanted:
        while not d.exists() and d != d.parent:
            missing.add(d)
            d = d.parent
    return sorted(missing, key=lambda d: len(d.parts))


def _temp(out_dir: Path, name: str, data: bytes) -> str:
    path = out_dir / name
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _mode())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def _sweep(out_dir: Path, names: Sequence[str]) -> None:
    """Remove the temporary files a killed run of furniplan left."""
    for name in (*names, MANIFEST):
        path = out_dir / name
        if path.parent.is_dir():
            for stray in path.parent.glob(f".{path.name}.*.part"):
                stray.unlink(missing_ok=True)
