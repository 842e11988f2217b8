"""Writing an export's files as one set: all or nothing, never over another's file."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from furniplan.output.file_set import EXPORTS, write_set


def write_files(out_dir: Path, files: Mapping[str, str | bytes], plan_id: str) -> tuple[Path, ...]:
    """Write ``files`` (relative path → content) under ``out_dir`` as one set.

    The files of an earlier export there go with it (so two exports never mix),
    a file furniplan did not write is never replaced (ConfigError), and on any
    failure the folder is left as it was (``OutputError`` naming the path).
    """
    data = {rel: c.encode() if isinstance(c, str) else c for rel, c in files.items()}
    write_set(out_dir, data, plan_id, kind=EXPORTS)
    return tuple(out_dir / rel for rel in data)
