"""The files of one plan are one set: the same plan id in each, put in place together,
and never a file furniplan did not write replaced."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from furniplan import deadline
from furniplan.cli import ExitCode
from furniplan.io import OUTPUT_NAMES, PNG_ID_KEY, write_outputs
from furniplan.output import OUTPUTS
from furniplan.pipeline import sequence_path

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "examples" / "box"


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "furniplan.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)


def ids(folder: Path) -> dict[str, str | None]:
    """The plan id each output file in ``folder`` carries (None: the file is absent)."""
    out: dict[str, str | None] = dict.fromkeys(OUTPUT_NAMES)
    if (folder / "plan.json").exists():
        out["plan.json"] = json.loads((folder / "plan.json").read_text())["plan_id"]
    if (folder / "plan.html").exists():
        page = (folder / "plan.html").read_text()
        m = re.search(r'name="furniplan-plan-id" content="([0-9a-f]+)"', page)
        out["plan.html"] = m.group(1) if m else ""
    for name in ("exploded.png", "storyboard.png"):
        if (folder / name).exists():
            with Image.open(folder / name) as im:
                out[name] = im.info.get(PNG_ID_KEY, "")
    return out


def generations(folder: Path) -> list[Path]:
    """The generation folders of the plan's set in ``folder``: one shown, more while
    a run writes (or after one was killed)."""
    store = folder / OUTPUTS
    return [p for p in store.iterdir() if p.is_dir() and not p.is_symlink()]


@pytest.fixture(scope="module")
def box():
    return sequence_path(BOX, units="mm")


def test_every_file_carries_the_plan_id(tmp_path):
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    found = ids(tmp_path)
    assert len(set(found.values())) == 1 and re.fullmatch(r"[0-9a-f]{16}", found["plan.json"])
    assert found["plan.json"] in (tmp_path / "plan.html").read_text().split('plan-id">')[1]


def test_files_it_did_not_write_are_never_touched(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "plan.json").write_text('{"my": "own plan"}')
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.INPUT
    assert "plan.json, which furniplan did not write" in r.stderr and "Traceback" not in r.stderr
    assert (tmp_path / "plan.json").read_text() == '{"my": "own plan"}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "plan.json"]
    (tmp_path / "plan.json").unlink()
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_figures_past_the_deadline_are_skipped_and_old_ones_removed(box, tmp_path):
    first = write_outputs(box.plan, box.assembly, tmp_path)
    assert len(first.paths) == 4
    other = sequence_path(BOX, units="mm", config=_paper())
    deadline.start(1e-9)
    try:
        written = write_outputs(other.plan, other.assembly, tmp_path)
    finally:
        deadline.stop()
    assert written.skipped == ("exploded.png", "storyboard.png")
    assert written.plan_id != first.plan_id
    found = ids(tmp_path)
    assert found == {"plan.json": written.plan_id, "plan.html": written.plan_id,
                     "exploded.png": None, "storyboard.png": None}  # fmt: skip


def _paper():
    from furniplan.config import PlanConfig

    return PlanConfig(strategy="paper")


def test_a_run_killed_while_writing_leaves_the_previous_set(tmp_path):
    out = tmp_path / "out"
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(out))
    assert r.returncode == ExitCode.OK, r.stderr
    before = ids(out)
    assert len(set(before.values())) == 1
    for delay in (0.0, 0.3):
        # Another plan of the same box (the paper's strategy: another id), killed while
        # its files are being written.
        proc = subprocess.Popen(
            [sys.executable, "-m", "furniplan.cli", "plan", str(BOX), "--units", "mm",
             "--no-arms", "--strategy", "paper", "--out", str(out)],
            cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            while proc.poll() is None and len(generations(out)) < 2:
                time.sleep(0.002)
            time.sleep(delay)
            assert proc.poll() is None, "the run finished before it could be killed"
            os.kill(proc.pid, signal.SIGKILL)
        finally:
            proc.wait()
        assert ids(out) == before, f"killed {delay} s into writing: the set is mixed"
    # The next run sweeps what the killed ones left and writes its whole set.
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--strategy", "paper",
                "--out", str(out))  # fmt: skip
    assert r.returncode == ExitCode.OK, r.stderr
    after = ids(out)
    assert len(set(after.values())) == 1 and after != before
    assert len(generations(out)) == 1  # the killed runs' leftovers swept


def test_a_part_named_with_html_is_escaped_in_the_page(tmp_path):
    """The page's markup never holds the name raw (the browser check is in test_browser.py)."""
    from conftest import write_stl_folder

    from furniplan.io import plan_id
    from furniplan.output import replay_html

    name = "<img src=x onerror=alert(1)>"
    folder = write_stl_folder(
        tmp_path / "bp",
        {"base": ((200, 200, 20), (0, 0, 10)), name: ((100, 100, 50), (0, 0, 45))},
    )
    planned = sequence_path(folder, units="mm")
    page = replay_html(
        planned.plan, planned.assembly, plan_id=plan_id(planned.plan, planned.assembly)
    )
    head, rest = page.split('id="furniplan-data">')
    data, tail = rest.split("</script>", 1)
    assert "<img" not in head + tail  # in the markup only escaped; in the data, JSON text
    assert "</" not in data
    assert name in {s["part"] for s in json.loads(data.replace("<\\/", "</"))["steps"]}


SET_A = {"plan.json": b"A", "plan.html": b"A", "exploded.png": b"A", "meshes/leg.stl": b"A"}
SET_B = {"plan.json": b"B", "plan.html": b"B", "storyboard.png": b"B", "meshes/top.stl": b"B"}
NAMES = ("plan.json", "plan.html", "exploded.png", "storyboard.png")
CALLS = ("replace", "symlink", "unlink", "rmdir", "mkdir", "link", "fsync", "open")


def shown(folder: Path) -> dict[str, bytes]:
    names = {*SET_A, *SET_B}
    return {n: (folder / n).read_bytes() for n in names if (folder / n).exists()}


def _write_killed_at(folder: Path, files: dict[str, bytes], k: int) -> bool:
    """Write ``files`` in a child process that dies (as by SIGKILL: no cleanup runs)
    just before its ``k``-th file-system call; whether it got that far."""
    from furniplan.output import file_set

    pid = os.fork()
    if pid == 0:  # the child
        count = iter(range(k))
        for call in CALLS:
            real = getattr(os, call)

            def dying(*a, _real=real, **kw):
                if next(count, None) is None:
                    os._exit(9)
                return _real(*a, **kw)

            setattr(os, call, dying)
        file_set.write_set(folder, files, "b", NAMES)
        os._exit(0)
    _, status = os.waitpid(pid, 0)
    return os.WEXITSTATUS(status) == 9


@pytest.mark.parametrize("start", ["store", "before the store"])
def test_a_kill_at_any_step_of_writing_shows_one_whole_set(tmp_path, start):
    """At every file-system call of a write, a kill leaves the old set or the new one
    shown whole, and the next write sweeps what it left."""
    from furniplan.output import write_set

    for k in range(1000):
        folder = tmp_path / str(k)
        if start == "store":
            write_set(folder, SET_A, "a", NAMES)
        else:  # a folder written before the store: regular files and a manifest
            for name, data in SET_A.items():
                (folder / name).parent.mkdir(parents=True, exist_ok=True)
                (folder / name).write_bytes(data)
            files = json.dumps({"plan_id": "a", "files": sorted(SET_A)})
            (folder / f"{OUTPUTS}.json").write_text(files)
        killed = _write_killed_at(folder, SET_B, k)
        assert shown(folder) in (SET_A, SET_B), f"killed before call {k}: a mixed set"
        write_set(folder, {"plan.json": b"C"}, "c", NAMES)
        assert shown(folder) == {"plan.json": b"C"}
        assert len(generations(folder)) == 1 and not (folder / "meshes").exists()
        if not killed:
            assert k > 10  # the write makes that many calls
            break
    else:
        pytest.fail("the write never finished")


def test_without_symbolic_links_the_files_are_renamed_into_place(tmp_path, monkeypatch):
    """A file system without links gets regular files, the earlier set's still replaced whole."""
    from furniplan.output import write_set

    def no_links(*a, **kw):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "symlink", no_links)
    write_set(tmp_path, SET_A, "a", NAMES)
    assert shown(tmp_path) == SET_A and not (tmp_path / "plan.json").is_symlink()
    write_set(tmp_path, SET_B, "b", NAMES)
    assert shown(tmp_path) == SET_B
    assert json.loads((tmp_path / f"{OUTPUTS}.json").read_text())["plan_id"] == "b"


def test_a_file_of_the_set_rewritten_in_place_is_still_furniplan_s(box, tmp_path):
    """``write_plan`` onto the plan.json of a set (a regular file now) keeps it the set's."""
    from furniplan.io import write_plan

    first = write_outputs(box.plan, box.assembly, tmp_path)
    write_plan(box.plan, tmp_path / "plan.json", box.assembly)
    assert not (tmp_path / "plan.json").is_symlink()
    other = sequence_path(BOX, units="mm", config=_paper())
    written = write_outputs(other.plan, other.assembly, tmp_path)
    assert written.plan_id != first.plan_id
    assert set(ids(tmp_path).values()) == {written.plan_id}
