"""A batch's workers die with it: SIGKILL, SIGTERM or Ctrl-C of ``furniplan batch`` leaves
no worker running, no task half-written, and a rerun that keeps every finished result.

Real worker processes on generated furniture; a hung task (the batch's test hook
``FURNIPLAN_TEST_HANG``) keeps a worker busy when the batch is stopped.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from furniplan.batch import read_csv
from furniplan.io import read_plan
from furniplan.models import bookshelf_options_for_parts, write_model

REPO = Path(__file__).resolve().parents[2]
PROC = Path("/proc")
pytestmark = pytest.mark.skipif(not (PROC / "self" / "stat").exists(), reason="needs /proc")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("inputs")
    write_model("box", root / "box")
    write_model("table", root / "table")
    write_model("bookshelf", root / "shelf", **bookshelf_options_for_parts(5))
    return root


def _children_by_parent() -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    for stat in PROC.glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue  # ended while listed
        fields = text.rsplit(")", 1)[1].split()  # after "pid (name)": state, ppid, ...
        if fields[0] != "Z":
            out.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return out


def _descendants(pid: int) -> set[int]:
    children, found, todo = _children_by_parent(), set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def _alive(pids: set[int]) -> set[int]:
    """The processes of ``pids`` still running (a zombie has ended)."""
    left = set()
    for pid in pids:
        try:
            state = (PROC / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            left.add(pid)
    return left


def _wait_until_gone(pids: set[int], within_s: float = 10.0) -> set[int]:
    end = time.monotonic() + within_s
    while _alive(pids) and time.monotonic() < end:
        time.sleep(0.1)
    return _alive(pids)


def _end(proc: subprocess.Popen[str], workers: set[int]) -> tuple[str, str]:
    """Leave nothing running, a test passed or not: the batch and any worker it left.
    Returns the batch's stdout and stderr."""
    proc.kill()
    for pid in _alive(workers):
        os.kill(pid, signal.SIGKILL)
    return proc.communicate(timeout=30)


def _start_batch(inputs: Path, out: Path, names: list[str], hang: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "furniplan.batch", *(str(inputs / n) for n in names)]
    cmd += ["--out", str(out), "--workers", "2", "--no-arms", "--timeout", "120"]
    env = {**os.environ, "FURNIPLAN_TEST_HANG": hang, "COLUMNS": "200"}
    # Ctrl-C as at a terminal: a shell that started this run in the background left
    # SIGINT ignored, and ignored signals are inherited.
    return subprocess.Popen(
        cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip


def _wait_for(path: Path, within_s: float = 90.0) -> None:
    end = time.monotonic() + within_s
    while not path.exists() and time.monotonic() < end:
        time.sleep(0.1)
    assert path.exists(), f"{path} never written"


def _no_half_written_task(out: Path) -> None:
    for folder in (p for p in out.iterdir() if p.is_dir()):
        if not (folder / "result.json").exists():
            assert not (folder / "plan.json").exists(), f"{folder.name}: a plan without a record"
        assert not list(folder.glob(".*.part")), f"{folder.name}: a temporary file left"


def test_a_killed_batch_leaves_no_worker_and_its_rerun_keeps_what_finished(
    inputs: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    names = ["box", "table", "shelf"]
    proc, workers = _start_batch(inputs, out, names, hang="table"), set()
    try:
        _wait_for(out / "box" / "result.json")
        workers = _descendants(proc.pid)
        assert workers, "the batch runs its tasks in worker processes"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        left = _wait_until_gone(workers)
        assert not left, f"workers {sorted(left)} outlived their batch by 10 s"
    finally:
        _end(proc, workers)
    _no_half_written_task(out)
    box = (out / "box" / "result.json").read_bytes()
    stamp = (out / "box" / "result.json").stat().st_mtime_ns

    rerun = subprocess.run(
        [sys.executable, "-m", "furniplan.batch", *(str(inputs / n) for n in names),
         "--out", str(out), "--workers", "2", "--no-arms", "--timeout", "120"],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert rerun.returncode == 0, rerun.stderr
    assert (out / "box" / "result.json").read_bytes() == box
    assert (out / "box" / "result.json").stat().st_mtime_ns == stamp, "box was planned again"
    statuses = {row["name"]: row["status"] for row in read_csv(out / "summary.csv")}
    assert statuses == dict.fromkeys(names, "planned")
    for name in names:
        assert read_plan(out / name / "plan.json").status == "planned"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_or_sigterm_ends_the_workers_and_keeps_finished_results(
    inputs: Path, tmp_path: Path, signum: int
) -> None:
    out = tmp_path / "out"
    proc, workers = _start_batch(inputs, out, ["box", "table"], hang="table"), set()
    try:
        _wait_for(out / "box" / "result.json")
        workers = _descendants(proc.pid)
        proc.send_signal(signum)
        proc.wait(timeout=90)
        left = _wait_until_gone(workers)
    finally:
        stdout, stderr = _end(proc, workers)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stdout and "Traceback" not in stderr
    assert not left, f"workers {sorted(left)} outlived their batch by 10 s"
    statuses = {row["name"]: row["status"] for row in read_csv(out / "summary.csv")}
    assert statuses == {"box": "planned"}
    assert read_plan(out / "box" / "plan.json").status == "planned"
    assert not (out / "table" / "result.json").exists()
    _no_half_written_task(out)


@pytest.mark.parametrize("death_signal", [True, False], ids=["signal", "watch-only"])
def test_a_worker_ends_when_its_parent_dies(tmp_path: Path, death_signal: bool) -> None:
    """A parent that starts a worker and dies at once: the worker is gone within 10 s,
    by the kernel's signal, or by watching its parent's pid alone."""
    worker = (
        "import os, sys, time\n"
        "from furniplan.batch.lifeline import die_with_parent\n"
        f"die_with_parent(os.getppid(), death_signal={death_signal})\n"
        "sys.stdout.write(f'{os.getpid()}\\n'); sys.stdout.flush()\n"
        "time.sleep(120)\n"
    )
    parent = (
        "import subprocess, sys\n"
        f"p = subprocess.Popen([sys.executable, '-c', {worker!r}], stdout=subprocess.PIPE, "
        "stderr=subprocess.DEVNULL, text=True)\n"
        "print(p.stdout.readline().strip(), flush=True)\n"  # the worker is watching: die
    )
    done = subprocess.run(
        [sys.executable, "-c", parent], capture_output=True, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    pid = int(done.stdout.split()[0])
    left = _wait_until_gone({pid})
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, "the worker outlived its parent by 10 s"
