"""furniplan's cache on disk: where it lives, whole-file writes, reads that mark an
entry as used, and a bound on each of its folders' size.

Every entry is named by a hash of what made it, so a new version of furniplan, or
of the file it was made from, names new entries and leaves the old ones unread.
Each folder (``assembly``, ``convex``, ``coacd``) is kept to ``FURNIPLAN_CACHE_MB``
(default ``DEFAULT_FOLDER_MB``) megabytes: past that, the entries used longest ago
are removed, down to three quarters of it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

DEFAULT_FOLDER_MB = 256.0


def cache_dir() -> Path:
    """Where furniplan keeps what it computes once per input: ``FURNIPLAN_CACHE_DIR``,
    else ``$XDG_CACHE_HOME/furniplan``, else ``~/.cache/furniplan``."""
    own = os.environ.get("FURNIPLAN_CACHE_DIR")
    if own:
        return Path(own)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "furniplan"


def save_arrays(path: Path, arrays: dict[str, Any]) -> None:
    """``arrays`` stored at ``path`` as an npz, whole (written beside it, then renamed),
    and its folder pruned to its bound; a cache that cannot be written is only not
    kept."""
    with contextlib.suppress(OSError):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as out:
                np.savez(out, **arrays)
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)
        prune(path.parent, _folder_bytes())


@contextlib.contextmanager
def open_arrays(path: Path) -> Iterator[Any]:
    """The npz at ``path``, opened (``np.load``; raises as it does), and marked as just
    used, so pruning keeps it longest."""
    with np.load(path, allow_pickle=False) as data:
        with contextlib.suppress(OSError):
            os.utime(path)
        yield data


def prune(folder: Path, max_bytes: float) -> None:
    """Remove the entries of ``folder`` used longest ago while it holds more than
    ``max_bytes``, down to three quarters of it (so not at every write)."""
    entries = []
    for p in folder.glob("*.npz"):
        with contextlib.suppress(OSError):
            st = p.stat()
            entries.append((st.st_mtime, st.st_size, p))
    total = sum(size for _, size, _ in entries)
    if total <= max_bytes:
        return
    for _, size, p in sorted(entries, key=lambda e: e[0]):
        if total <= 0.75 * max_bytes:
            break
        with contextlib.suppress(OSError):
            p.unlink()
            total -= size


def _folder_bytes() -> float:
    """Each folder's bound: ``FURNIPLAN_CACHE_MB`` megabytes, else the default."""
    try:
        mb = float(os.environ.get("FURNIPLAN_CACHE_MB", DEFAULT_FOLDER_MB))
    except ValueError:
        mb = DEFAULT_FOLDER_MB
    return max(mb, 0.0) * 2**20
