"""Writing a set of files into a folder so that the folder never mixes two sets.

Every file is first written under a temporary name (``.plan.json.<random>.part``);
only when all are written is the manifest (``.furniplan-outputs.json``: the set's
names and plan id) replaced and the files renamed into place, in one quick burst.
A run killed before that leaves the previous set whole (its stray ``.part``
files are swept by the next run). furniplan replaces or removes only files it
wrote: those the manifest lists, or, in a folder written before manifests, the
known output names beside a furniplan plan.json.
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


def _mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def owned(out_dir: Path, names: Sequence[str]) -> set[str]:
    """The files in ``out_dir`` furniplan wrote (and so may replace)."""
    try:
        listed = json.loads((out_dir / MANIFEST).read_text())["files"]
        return {n for n in listed if isinstance(n, str) and "/" not in n}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    try:  # a folder from before manifests: its plan.json says whose the set is
        head = (out_dir / "plan.json").read_bytes()[:200]
    except OSError:
        return set()
    return set(names) if b'"furniplan-plan"' in head else set()


def check_writable(out_dir: Path, names: Sequence[str]) -> None:
    """Raise ``ConfigError`` when ``out_dir`` holds a file of ``names`` furniplan did not write."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return
    ours = owned(out_dir, names)
    foreign = [n for n in names if (out_dir / n).exists() and n not in ours]
    foreign += [n for n in names if (out_dir / n).is_dir()]
    if foreign:
        raise ConfigError(
            f"--out {out_dir}: holds {', '.join(sorted(set(foreign)))}, which furniplan did "
            "not write; give another folder (furniplan never replaces files it did not write)"
        )


def write_set(out_dir: Path, files: dict[str, bytes], plan_id: str, names: Sequence[str]) -> None:
    """Put ``files`` (name → content) into ``out_dir`` as one set with id ``plan_id``.

    names: every name the set may have; those of an older set that ``files`` lacks
    (figures skipped this time) are removed with it, so no old file stays beside
    the new ones. Raises ``ConfigError`` when a name is taken by a file furniplan
    did not write; on any error the folder is as it was.
    """
    out_dir = Path(out_dir)
    check_writable(out_dir, names)
    created = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    _sweep(out_dir, names)
    temps: dict[str, str] = {}
    try:
        for name, data in files.items():
            temps[name] = _temp(out_dir, name, data)
        manifest = json.dumps({"plan_id": plan_id, "files": sorted(files)}, indent=1)
        temps[MANIFEST] = _temp(out_dir, MANIFEST, manifest.encode())
    except BaseException:
        for tmp in temps.values():
            Path(tmp).unlink(missing_ok=True)
        if created:
            with contextlib.suppress(OSError):
                out_dir.rmdir()
        raise
    # The burst: the manifest first, so a file renamed in is always one furniplan owns.
    os.replace(temps.pop(MANIFEST), out_dir / MANIFEST)
    for name, tmp in temps.items():
        os.replace(tmp, out_dir / name)
    for name in names:
        if name not in files:
            (out_dir / name).unlink(missing_ok=True)


def _temp(out_dir: Path, name: str, data: bytes) -> str:
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".part", dir=out_dir)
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
        for stray in out_dir.glob(f".{name}.*.part"):
            stray.unlink(missing_ok=True)
