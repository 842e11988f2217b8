"""Writing an export's files as one set: all or nothing, never over another's file."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from furniplan.errors import ConfigError
from furniplan.output.file_set import EXPORTS, write_set


def write_files(out_dir: Path, files: Mapping[str, str | bytes], plan_id: str) -> tuple[Path, ...]:
    """Write ``files`` (relative path → content) under ``out_dir`` as one set.

    The files of an earlier export there go with it (so two exports never mix),
    a file furniplan did not write is never replaced (ConfigError), and on any
    failure the folder is left as it was (ConfigError).
    """
    data = {rel: c.encode() if isinstance(c, str) else c for rel, c in files.items()}
    try:
        write_set(out_dir, data, plan_id, kind=EXPORTS)
    except OSError as e:
        raise ConfigError(
            f"--out {out_dir}: cannot write the export there ({e.strerror or e}); "
            "choose a folder you can write to"
        ) from None
    return tuple(out_dir / rel for rel in data)
