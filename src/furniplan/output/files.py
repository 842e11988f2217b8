"""Writing output files so that a failure never leaves a half-written one, and says
which path could not be written and why (``OutputError``)."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from furniplan.errors import OutputError

_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
_DENIED = (errno.EACCES, errno.EPERM, errno.EROFS)


def cannot_write(target: Path | str, e: OSError, where: str = "") -> OutputError:
    """The error for ``e`` while writing ``target``: the path the system names (else
    ``target``), the cause, what to do. where: "--out DIR" when a folder was asked for."""
    path = e.filename2 or e.filename or target
    if e.errno in _FULL:
        todo = "free some space, or give a folder on another disk"
    elif e.errno in _DENIED:
        todo = "give a folder you can write to"
    else:
        todo = "give another folder"
    cause = e.strerror or type(e).__name__
    head = f"{where}: " if where else ""
    return OutputError(
        f"{head}cannot write {path} ({cause}); {todo}; what was there before is unchanged"
    )


def write_atomic(path: Path, data: str | bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, then rename it into place.

    A failure (``OutputError`` naming the path) leaves ``path`` as it was and no
    temporary file.
    """
    path = Path(path)
    try:
        return _write_atomic(path, data)
    except OSError as e:
        raise cannot_write(path, e) from None


def _write_atomic(path: Path, data: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        # mkstemp makes the file private; give it the mode a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
