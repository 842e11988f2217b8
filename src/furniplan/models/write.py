"""``write_model``: a model as a blueprint folder, one binary STL (mm) per part."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from trimesh.exchange.stl import export_stl

from furniplan.errors import ConfigError
from furniplan.models.registry import make_model


def write_model(name: str, out_dir: Path, overwrite: bool = False, **options: Any) -> list[Path]:
    """Write model ``name`` into ``out_dir`` as ``<part>.stl`` files, binary, millimetres.

    The folder is created if needed. A folder that already holds anything is
    refused with ``ConfigError`` unless ``overwrite`` is true; then the part
    files are replaced and other ``.stl`` files (parts of an older blueprint
    that would otherwise join this one) are removed; other files are kept.
    Every file is written under a temporary name first and renamed once all
    are written, so an error leaves no partial file behind. Returns the
    written paths in part order.
    """
    out_dir = Path(out_dir)
    parts = make_model(name, **options)  # bad options fail before touching the disk
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"{out_dir} exists and is not a folder; give a folder to write into")
    existing = sorted(p.name for p in out_dir.iterdir()) if out_dir.is_dir() else []
    if existing and not overwrite:
        shown = ", ".join(existing[:5]) + (", ..." if len(existing) > 5 else "")
        raise ConfigError(
            f"{out_dir} is not empty ({shown}); choose an empty folder or pass overwrite"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    targets = [out_dir / f"{part}.stl" for part in parts]
    temps: list[Path] = []
    try:
        for mesh in parts.values():
            fd, tmp_name = tempfile.mkstemp(prefix=".", suffix=".stl.tmp", dir=out_dir)
            temps.append(Path(tmp_name))
            with os.fdopen(fd, "wb") as handle:
                handle.write(export_stl(mesh))
            os.chmod(tmp_name, 0o644)  # mkstemp makes owner-only files
        wanted = {t.name for t in targets}
        for stale in out_dir.glob("*.stl"):
            if stale.name not in wanted and stale.is_file():
                stale.unlink()
        for tmp, target in zip(temps, targets, strict=True):
            os.replace(tmp, target)
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
    return targets
