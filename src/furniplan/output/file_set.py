"""Writing a set of files into a folder so that the folder never mixes two sets.

A set's files live in a generation folder inside a hidden store
(``.furniplan-outputs/<generation>/``, with ``.manifest.json``: the set's names
and plan id), and ``current`` in the store is a symbolic link to the generation
shown. Each visible name (``plan.json``) is a fixed relative link through
``current`` (``.furniplan-outputs/current/plan.json``). A new set is written
whole into a new generation; then one rename of ``current`` shows it: every
name switches at once, and a name the new set lacks dangles (absent) until it
is removed. A run killed at any point leaves the previous set whole or the new
one whole, never a mix; its leftovers are swept by the next run.

furniplan replaces or removes only files it wrote: its own links, or, in a
folder written before the store, the files its manifest (``.furniplan-outputs.json``)
lists or the known output names beside a furniplan plan.json; such a folder is
adopted into the store first, file by identical file. A set of another kind
(an export, ``.furniplan-export``) keeps its own store, so two sets can share a
folder; its names may be relative paths below the folder (``meshes/leg.stl``).
On a file system without symbolic links the files are renamed into place one
by one instead: all are written first, but a kill during the renames can mix.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from furniplan.errors import ConfigError
from furniplan.output.files import cannot_write

OUTPUTS = ".furniplan-outputs"
EXPORTS = ".furniplan-export"
CURRENT = "current"
MANIFEST = ".manifest.json"
# A refused link that says the folder takes no file at all, rather than no links.
_NOT_WRITABLE = (errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EROFS, errno.EIO)


def _inside(name: str) -> bool:
    """Whether ``name`` is a relative path below the folder (a crafted manifest's
    ``../x`` or ``/etc/x`` is nothing furniplan wrote)."""
    parts = name.split("/")
    return bool(name) and all(p not in ("", ".", "..") for p in parts) and "\\" not in name


def manifest(out_dir: Path, kind: str = OUTPUTS) -> dict | None:
    """The manifest of the set of ``kind`` shown in ``out_dir`` (None: there is none)."""
    try:
        data = json.loads((Path(out_dir) / kind / CURRENT / MANIFEST).read_text())
        return data if isinstance(data, dict) else None
    except (OSError, ValueError):
        return None


def _listed(data: object) -> set[str]:
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, list):
        return set()
    return {n for n in files if isinstance(n, str) and _inside(n)}


def _link_target(name: str, kind: str) -> str:
    """The fixed relative link that the visible ``name`` is."""
    return os.path.join(*[".."] * name.count("/"), kind, CURRENT, name)


def _is_our_link(out_dir: Path, name: str, kind: str) -> bool:
    path = out_dir / name
    return path.is_symlink() and os.readlink(path) == _link_target(name, kind)


def _legacy(out_dir: Path, names: Sequence[str], kind: str) -> set[str]:
    """Regular files of the set: written before the store (listed by the old manifest,
    or, for plan outputs in a folder from before manifests, beside its plan.json), or
    over a link of the store's set (``write_plan`` onto its plan.json)."""
    try:
        listed = _listed(json.loads((out_dir / f"{kind}.json").read_text()))
    except (OSError, ValueError):
        listed = set()
        if kind == OUTPUTS:
            with contextlib.suppress(OSError):
                if b'"furniplan-plan"' in (out_dir / "plan.json").read_bytes()[:200]:
                    listed = set(names)
    listed |= _listed(manifest(out_dir, kind))
    return {n for n in listed if (out_dir / n).is_file() and not (out_dir / n).is_symlink()}


def owned(out_dir: Path, names: Sequence[str], kind: str = OUTPUTS) -> set[str]:
    """The names in ``out_dir`` of the set of ``kind`` furniplan wrote (and so may replace)."""
    out_dir = Path(out_dir)
    shown = {n for n in _listed(manifest(out_dir, kind)) if _is_our_link(out_dir, n, kind)}
    return shown | _legacy(out_dir, names, kind)


def check_writable(out_dir: Path, names: Iterable[str], kind: str = OUTPUTS) -> None:
    """Raise ``ConfigError`` when ``out_dir`` holds a file of ``names`` furniplan did not write."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return
    names = sorted(set(names))
    legacy = _legacy(out_dir, names, kind)
    foreign = [
        n
        for n in names
        if os.path.lexists(out_dir / n) and n not in legacy and not _is_our_link(out_dir, n, kind)
    ]
    if foreign:
        raise ConfigError(
            f"--out {out_dir}: holds {', '.join(foreign)}, which furniplan did "
            "not write; give another folder (furniplan never replaces files it did not write)"
        )


def write_set(
    out_dir: Path,
    files: Mapping[str, bytes],
    plan_id: str,
    names: Sequence[str] = (),
    kind: str = OUTPUTS,
) -> None:
    """Show ``files`` (name → content) in ``out_dir`` as one set of ``kind`` with id ``plan_id``.

    The names of the previous set that ``files`` lacks (figures skipped this
    time) go with it. names: every name a set of this kind may have (to
    recognise one written before manifests). Raises ``ConfigError`` when a name
    is taken by a file furniplan did not write, and ``OutputError`` naming the
    path when the system refuses a write (a full disk, a folder not writable);
    on any error the folder shows what it showed before, and nothing of this
    write is left in it.
    """
    out_dir = Path(out_dir)
    check_writable(out_dir, [*files, *names], kind)
    created = _missing_dirs(out_dir, [*files, kind])
    try:
        for d in created:
            d.mkdir()
        _write_set(out_dir, files, plan_id, names, kind)
    except BaseException as e:
        _undo(out_dir, kind, created)
        if isinstance(e, OSError):
            raise cannot_write(out_dir, e, f"--out {out_dir}") from None
        raise


def _write_set(
    out_dir: Path, files: Mapping[str, bytes], plan_id: str, names: Sequence[str], kind: str
) -> None:
    store = out_dir / kind
    if not _links_work(store):
        return _rename_in(out_dir, dict(files), plan_id, names, kind)
    _sweep(out_dir, kind)
    generation = _generation(store, files, plan_id)
    _adopt(out_dir, names, kind)
    for name in files:
        if not _is_our_link(out_dir, name, kind):
            (out_dir / name).parent.mkdir(parents=True, exist_ok=True)
            os.symlink(_link_target(name, kind), out_dir / name)  # dangles until the swap
    _show(store, generation)
    with contextlib.suppress(OSError):  # the new set is shown; the next write sweeps the rest
        _sweep(out_dir, kind)  # the old generation, with the names only it had


def _undo(out_dir: Path, kind: str, created: Sequence[Path]) -> None:
    """After a failed write: what it added goes (generations not shown, the links to
    their names, a store showing nothing, the folders it made), what was shown stays."""
    store = out_dir / kind
    with contextlib.suppress(OSError):
        if store.is_dir():
            _sweep(out_dir, kind)
            if not (store / CURRENT).is_symlink():
                shutil.rmtree(store, ignore_errors=True)
    for d in reversed(created):
        with contextlib.suppress(OSError):
            d.rmdir()


def _links_work(store: Path) -> bool:
    """Whether the folder takes symbolic links (raises when it takes nothing at all)."""
    store.mkdir(exist_ok=True)
    probe = store / f".probe-{os.getpid()}"
    try:
        probe.unlink(missing_ok=True)
        os.symlink(CURRENT, probe)
    except OSError as e:
        if e.errno in _NOT_WRITABLE:
            raise
        return False
    probe.unlink()
    return True


def _generation(store: Path, files: Mapping[str, bytes], plan_id: str) -> Path:
    """A new generation folder in ``store`` holding ``files`` and their manifest."""
    generation = Path(tempfile.mkdtemp(dir=store))
    listing = json.dumps({"plan_id": plan_id, "files": sorted(files)}, indent=1).encode()
    try:
        for name, data in {**files, MANIFEST: listing}.items():
            _write(generation / name, data)
    except BaseException:
        shutil.rmtree(generation, ignore_errors=True)
        raise
    return generation


def _show(store: Path, generation: Path) -> None:
    """The one rename that switches every name of the set to ``generation``."""
    link = store / f".{CURRENT}-{generation.name}"
    link.unlink(missing_ok=True)
    os.symlink(generation.name, link)
    os.replace(link, store / CURRENT)
    # The set is shown now, its files already on disk: the folder's own sync is best effort.
    with contextlib.suppress(OSError):
        fd = os.open(store, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _adopt(out_dir: Path, names: Sequence[str], kind: str) -> None:
    """Bring files written before the store under it, each shown unchanged throughout:
    a generation holds them (and what ``current`` showed) before each becomes a link."""
    legacy = _legacy(out_dir, names, kind)
    if not legacy:
        return
    shown = {n for n in _listed(manifest(out_dir, kind)) if _is_our_link(out_dir, n, kind)}
    store = out_dir / kind
    generation = Path(tempfile.mkdtemp(dir=store))
    for name in sorted(legacy | shown):
        source = (out_dir / name).resolve()
        (generation / name).parent.mkdir(parents=True, exist_ok=True)
        try:
            os.link(source, generation / name)
        except OSError:
            shutil.copy2(source, generation / name)
    plan_id = (manifest(out_dir, kind) or {}).get("plan_id", "")
    listing = {"plan_id": plan_id, "files": sorted(legacy | shown)}
    _write(generation / MANIFEST, json.dumps(listing, indent=1).encode())
    _show(store, generation)
    for name in sorted(legacy):
        link = out_dir / f"{name}.furniplan-link"
        link.unlink(missing_ok=True)
        os.symlink(_link_target(name, kind), link)
        os.replace(link, out_dir / name)
    (out_dir / f"{kind}.json").unlink(missing_ok=True)


def _remove(out_dir: Path, name: str, kind: str) -> None:
    """Remove the link ``name`` of an old set, if it dangles, and the folders it leaves empty."""
    if not _is_our_link(out_dir, name, kind) or (out_dir / name).exists():
        return
    (out_dir / name).unlink()
    folder = (out_dir / name).parent
    while folder != out_dir and not any(folder.iterdir()):
        folder.rmdir()
        folder = folder.parent


def _sweep(out_dir: Path, kind: str) -> None:
    """Remove from the store every generation but the one shown (those of killed runs
    and replaced sets), with the links to names only they list."""
    store = out_dir / kind
    current = store / CURRENT
    shown = os.readlink(current) if current.is_symlink() else None
    keep = _listed(manifest(out_dir, kind))
    for entry in store.iterdir():
        if entry.name in (CURRENT, shown):
            continue
        if entry.is_dir() and not entry.is_symlink():
            for name in sorted(_listed(_read_json(entry / MANIFEST)) - keep):
                _remove(out_dir, name, kind)
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)


def _missing_dirs(out_dir: Path, names: Sequence[str]) -> list[Path]:
    """The folders to create for ``names`` below ``out_dir``, outermost first."""
    wanted = {out_dir} | {(out_dir / n).parent for n in names}
    missing: set[Path] = set()
    for d in wanted:
        while not d.exists() and d != d.parent:
            missing.add(d)
            d = d.parent
    return sorted(missing, key=lambda d: len(d.parts))


def _mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(path, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except OSError as e:
        e.filename = e.filename or str(path)  # a full disk's write names no file
        raise
    os.chmod(path, _mode())


def _rename_in(
    out_dir: Path, files: dict[str, bytes], plan_id: str, names: Sequence[str], kind: str
) -> None:
    """Without symbolic links: every file written under a temporary name, then all
    renamed into place (regular files, with the old manifest beside them)."""
    old = _listed(_read_json(out_dir / f"{kind}.json")) | _legacy(out_dir, names, kind)
    listing = json.dumps({"plan_id": plan_id, "files": sorted(files)}, indent=1).encode()
    for name in {*files, *names, f"{kind}.json"}:  # what killed runs left
        path = out_dir / name
        if path.parent.is_dir():
            for stray in path.parent.glob(f".{path.name}.*.part"):
                stray.unlink(missing_ok=True)
    temps: dict[Path, Path] = {}
    try:
        for name, data in {**files, f"{kind}.json": listing}.items():
            path = out_dir / name
            fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
            os.close(fd)
            temps[path] = Path(temp)
            _write(temps[path], data)
    except BaseException:
        for written in temps.values():
            written.unlink(missing_ok=True)
        raise
    for path, written in temps.items():
        os.replace(written, path)
    for name in sorted(old - set(files)):
        (out_dir / name).unlink(missing_ok=True)


def _read_json(path: Path) -> object:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
