"""Faults while writing: a full disk or a folder that stops being writable, injected at
every file-system call of a write. The answer is an ``OutputError`` (exit 1) naming the
path, the earlier set shown unchanged, and nothing of the failed write left behind."""

from __future__ import annotations

import builtins
import errno
import json
import lzma
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from conftest import TINY, write_stl_folder
from conftest import run_command as _run

from furniplan.cli import ExitCode
from furniplan.errors import OutputError
from furniplan.output import EXPORTS, OUTPUTS, file_set, write_atomic, write_set

SET_A = {"plan.json": b"A", "plan.html": b"A", "exploded.png": b"A", "meshes/leg.stl": b"A"}
SET_B = {"plan.json": b"B", "plan.html": b"B", "storyboard.png": b"B", "meshes/top.stl": b"B"}
NAMES = ("plan.json", "plan.html", "exploded.png", "storyboard.png")
# The calls that make something (a delete never fails for want of space or rights).
MAKING = ("replace", "symlink", "mkdir", "link", "fsync", "open", "rename")
FAULTS = {errno.ENOSPC: "No space left on device", errno.EACCES: "Permission denied"}


class Faults:
    """Counts the making calls on paths under ``root``; from the ``at``-th on (or only
    there, when ``once``), each fails with ``code``."""

    def __init__(self, root: Path, at: int, code: int, once: bool) -> None:
        self.root, self.at, self.code, self.once = str(root), at, code, once
        self.calls = 0
        self.fired = False

    def check(self, *paths: object) -> None:
        if not any(str(p).startswith(self.root) for p in paths if isinstance(p, str | Path)):
            return
        self.calls += 1
        if self.calls == self.at or (not self.once and self.calls > self.at):
            self.fired = True
            # As the system raises it: a two-path call (link, rename) names both.
            names = [str(p) for p in paths if isinstance(p, str | Path)]
            second = names[1] if len(names) > 1 else None
            raise OSError(self.code, os.strerror(self.code), names[0], None, second)


@contextmanager
def injected(monkeypatch: pytest.MonkeyPatch, faults: Faults) -> Iterator[None]:
    """The faults on ``os``'s making calls and on file writes (a full disk fails the
    write, not the open), undone on leaving."""
    with monkeypatch.context() as m:
        for call in MAKING:
            real = getattr(os, call)

            def failing(*a, _real=real, _call=call, **kw):
                if _call != "open" or a[1] & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
                    faults.check(*a[:2])  # (a folder opened to read or delete is no write)
                return _real(*a, **kw)

            m.setattr(os, call, failing)
        real_open = builtins.open

        def opening(path, mode="r", *a, **kw):
            f = real_open(path, mode, *a, **kw)
            if "w" in mode or "a" in mode:
                real_write = f.write

                def write(data, _path=path):
                    faults.check(_path)
                    return real_write(data)

                f.write = write
            return f

        m.setattr(file_set, "open", opening, raising=False)
        yield


def tree(folder: Path) -> dict[str, str]:
    """Every entry below ``folder``: a link's target, a file's content, or "dir"."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = Path(root) / name
            rel = str(p.relative_to(folder))
            if p.is_symlink():
                out[rel] = "-> " + os.readlink(p)
            elif p.is_dir():
                out[rel] = "dir"
            else:
                out[rel] = p.read_bytes().decode(errors="replace")
    return out


def shown(folder: Path) -> dict[str, bytes]:
    names = {*SET_A, *SET_B}
    return {n: (folder / n).read_bytes() for n in names if (folder / n).exists()}


@pytest.mark.parametrize("kind", [OUTPUTS, EXPORTS])
@pytest.mark.parametrize("code", sorted(FAULTS), ids=lambda c: errno.errorcode[c])
@pytest.mark.parametrize("once", [True, False], ids=["once", "from-then-on"])
@pytest.mark.parametrize("earlier", [True, False], ids=["over-a-set", "new-folder"])
def test_a_fault_at_any_call_leaves_the_earlier_set_and_no_trace(
    tmp_path, monkeypatch, kind, code, once, earlier
):
    for k in range(1, 500):
        folder = tmp_path / str(k) / "out"
        folder.parent.mkdir()
        if earlier:
            write_set(folder, SET_A, "a", NAMES, kind)
            (folder / "notes.txt").write_text("mine")
        before = tree(folder.parent)
        faults = Faults(folder.parent, k, code, once)
        try:
            with injected(monkeypatch, faults):
                write_set(folder, SET_B, "b", NAMES, kind)
        except OutputError as e:
            assert faults.fired
            message = str(e)
            assert f"--out {folder}: cannot write {folder}" in message, message
            assert FAULTS[code] in message and "unchanged" in message
            assert tree(folder.parent) == before, f"fault at call {k}: the folder changed"
            continue
        assert not faults.fired or once, "a fault that lasts cannot be written through"
        if not faults.fired:
            assert k > 10, "the write makes that many calls"
            break
        assert shown(folder) == SET_B  # a fault the write recovered from (a sweep's)
    else:
        pytest.fail("the write never finished")
    assert shown(folder) == SET_B
    assert len([p for p in (folder / kind).iterdir() if not p.is_symlink()]) == 1


def test_write_atomic_names_the_path_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    path = tmp_path / "result.json"
    path.write_text("earlier")
    for code in FAULTS:
        with monkeypatch.context() as m:
            m.setattr(os, "replace", lambda *a, _c=code: (_ for _ in ()).throw(OSError(_c, "x")))
            with pytest.raises(OutputError, match=rf"cannot write {path} \(x\)"):
                write_atomic(path, "new")
        assert path.read_text() == "earlier"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


# --- the commands: plan --out and export --out, in this process so the writer's faults
# reach them.

SHIPPED_PLAN = Path(__file__).parents[1] / "data" / "box_on_its_side_plan_2.0.json.xz"


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[Path, Path]:
    """A tiny blueprint and its --no-arms plan's folder, written once."""
    root = tmp_path_factory.mktemp("planned")
    blueprint = write_stl_folder(root / "tiny", TINY)
    assert _run(["plan", str(blueprint), "--units", "mm", "--no-arms", "--quiet",
                 "--out", str(root / "out")]) == ExitCode.OK  # fmt: skip
    return blueprint, root / "out"


@pytest.mark.parametrize("code", sorted(FAULTS), ids=lambda c: errno.errorcode[c])
@pytest.mark.usefixtures("no_command_deadline")
def test_plan_out_on_a_full_disk_or_a_locked_folder_exits_1_naming_the_path(
    planned, tmp_path, monkeypatch, capsys, code
):
    blueprint, first = planned
    out = tmp_path / "out"
    assert _run(["plan", str(blueprint), "--units", "mm", "--no-arms", "--quiet",
                 "--out", str(out)]) == ExitCode.OK  # fmt: skip
    before = tree(out)
    plan_id = json.loads((out / "plan.json").read_text())["plan_id"]
    faults = Faults(out, 3, code, once=False)  # the store's generation made, then a fault
    with injected(monkeypatch, faults):
        argv = ["plan", str(blueprint), "--units", "mm", "--no-arms", "--strategy", "paper",
                "--quiet", "--out", str(out)]  # fmt: skip
        code_ = _run(argv)
    err = capsys.readouterr().err
    assert faults.fired and code_ == ExitCode.INPUT, err
    assert f"cannot write {out}" in err and FAULTS[code] in err
    assert "Traceback" not in err
    assert tree(out) == before
    assert json.loads((out / "plan.json").read_text())["plan_id"] == plan_id


@pytest.mark.parametrize("code", sorted(FAULTS), ids=lambda c: errno.errorcode[c])
@pytest.mark.usefixtures("no_command_deadline")
def test_an_export_on_a_full_disk_or_a_locked_folder_exits_1_naming_the_path(
    tmp_path, monkeypatch, capsys, code
):
    plan = tmp_path / "plan.json"  # a shipped plan with both arms (the CSV needs no meshes)
    plan.write_bytes(lzma.decompress(SHIPPED_PLAN.read_bytes()))
    out = tmp_path / "export"
    argv = ["export", str(plan), "--format", "csv", "--out", str(out)]
    assert _run(argv) == ExitCode.OK
    (out / "mine.txt").write_text("mine")
    before = tree(out)
    faults = Faults(out, 1, code, once=False)
    with injected(monkeypatch, faults):
        code_ = _run([*argv[:3], "ros2", "--out", str(out)])
    err = capsys.readouterr().err
    assert faults.fired and code_ == ExitCode.INPUT, err
    assert f"--out {out}: cannot write {out}" in err and FAULTS[code] in err
    assert "Traceback" not in err
    assert tree(out) == before
