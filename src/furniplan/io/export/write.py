"""Writing an export's files all or nothing."""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path

from furniplan.errors import ConfigError
from furniplan.output.files import write_atomic


def _missing_dirs(path: Path) -> list[Path]:
    """``path`` and those of its parents that do not exist yet, outermost first."""
    out = []
    while not path.exists() and path != path.parent:
        out.append(path)
        path = path.parent
    return out[::-1]


def write_files(out_dir: Path, files: Mapping[str, str | bytes]) -> tuple[Path, ...]:
    """Write ``files`` (relative path → content) under ``out_dir``, each atomically;
    on any failure remove what this call wrote and created, and raise ConfigError."""
    created = _missing_dirs(out_dir)
    written: list[Path] = []
    try:
        for rel, content in files.items():
            path = out_dir / rel
            created += [d for d in _missing_dirs(path.parent) if d not in created]
            written.append(write_atomic(path, content))
    except OSError as e:
        for path in written:
            path.unlink(missing_ok=True)
        for d in reversed(created):
            shutil.rmtree(d, ignore_errors=True)
        raise ConfigError(
            f"--out {out_dir}: cannot write the export there ({e.strerror or e}); "
            "choose a folder you can write to"
        ) from None
    return tuple(written)
