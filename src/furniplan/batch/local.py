"""Running batch tasks in local worker processes, with per-task timeouts and crash isolation.

Each worker is a ``spawn``-ed process that imports the planner, says it is
ready, then plans one task at a time. A task past its time limit has its
worker killed (reported "timeout"); a worker that dies (segfault,
``os._exit``, the kernel's OOM killer) is reported "crashed". Either way a
fresh worker takes its place and the batch goes on. A worker ends when the
batch's process dies, however it dies (``lifeline.die_with_parent``).
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing as mp
import os
import signal
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from furniplan.batch.lifeline import die_with_parent
from furniplan.batch.store import LOG_NAME, job_dir
from furniplan.batch.task import Task, TaskOutput, record, run_task
from furniplan.deadline import wait_s

# Beyond the planner's own limit a task may run this long (loading meshes is
# not inside the planner's limit) before it is killed.
KILL_GRACE_S = 2.0
# Imported before a worker says it is ready, so a task's clock never counts them.
_PRELOAD = ("furniplan.pipeline", "furniplan.blueprint", "furniplan.sequence.planner")
_READY = "ready"
_MAX_START_FAILURES = 3


def kill_after_s(task: Task) -> float:
    return task.timeout_s + KILL_GRACE_S


def _worker_main(conn: Connection, out_dir: str, arms: bool, parent_pid: int) -> None:
    die_with_parent(parent_pid)  # first: importing the planner takes seconds
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    for module in _PRELOAD + (("furniplan.two_arm.planner",) if arms else ()):
        importlib.import_module(module)
    conn.send(_READY)
    while True:
        task = conn.recv()
        if task is None:
            return
        conn.send(run_task(task, job_dir(Path(out_dir), task.name) / LOG_NAME))


@dataclass
class _Worker:
    process: Any  # multiprocessing's SpawnProcess
    conn: Connection
    ready: bool = False
    task: Task | None = None
    started: float = 0.0


class LocalRunner:
    """Runs tasks in ``workers`` processes; outputs reach ``on_output`` in the calling process."""

    def __init__(self, workers: int) -> None:
        self.workers = max(1, workers)
        self._ctx = mp.get_context("spawn")

    def run(
        self, tasks: list[Task], out_dir: Path, on_output: Callable[[TaskOutput], None]
    ) -> None:
        pending = deque(tasks)
        arms = any(t.arms for t in tasks)
        pool: list[_Worker] = []
        start_failures = 0
        try:
            pool = [self._spawn(out_dir, arms) for _ in range(min(self.workers, len(tasks)))]
            while pending or any(w.task is not None for w in pool):
                for w in pool:
                    if w.ready and w.task is None and pending:
                        w.task, w.started = pending.popleft(), time.monotonic()
                        w.conn.send(w.task)
                watched = [w for w in pool if w.task is not None or not w.ready]
                deadlines = [w.started + kill_after_s(w.task) for w in watched if w.task]
                left = None if not deadlines else wait_s(min(deadlines) - time.monotonic())
                handles = [w.conn for w in watched] + [w.process.sentinel for w in watched]
                ready = set(wait(handles, timeout=left))
                for i, w in enumerate(pool):
                    if not w.ready:
                        if w.conn in ready and _recv(w) == _READY:
                            w.ready = True
                        elif not w.process.is_alive():
                            start_failures += 1
                            if start_failures >= _MAX_START_FAILURES:
                                raise RuntimeError(
                                    f"batch worker processes fail to start: {_death(w)}"
                                )
                            pool[i] = self._replace(w, out_dir, arms)
                        continue
                    if w.task is None:
                        continue
                    out = _recv(w) if w.conn in ready else None
                    if isinstance(out, TaskOutput):
                        w.task = None
                        on_output(out)
                    elif not w.process.is_alive():
                        on_output(TaskOutput(record(w.task, "crashed", _death(w), _age(w)), None))
                        pool[i] = self._replace(w, out_dir, arms)
                    elif _age(w) > kill_after_s(w.task):
                        reason = f"killed: still running after {kill_after_s(w.task):g} s"
                        on_output(TaskOutput(record(w.task, "timeout", reason, _age(w)), None))
                        pool[i] = self._replace(w, out_dir, arms)
        finally:
            for w in pool:
                _stop(w)

    def _spawn(self, out_dir: Path, arms: bool) -> _Worker:
        parent, child = self._ctx.Pipe()
        args = (child, str(out_dir), arms, os.getpid())
        p = self._ctx.Process(target=_worker_main, args=args, daemon=True)
        p.start()
        child.close()
        return _Worker(p, parent)

    def _replace(self, w: _Worker, out_dir: Path, arms: bool) -> _Worker:
        _stop(w)
        return self._spawn(out_dir, arms)


def _recv(w: _Worker) -> object:
    """The worker's message, or None when it died (then its process is joined)."""
    try:
        return w.conn.recv()
    except (EOFError, OSError):
        w.process.join(timeout=5.0)
        return None


def _age(w: _Worker) -> float:
    return time.monotonic() - w.started


def _death(w: _Worker) -> str:
    code = w.process.exitcode
    if code is not None and code < 0:
        try:
            return f"worker died from signal {signal.Signals(-code).name}"
        except ValueError:
            return f"worker died from signal {-code}"
    return f"worker exited with code {code}"


def _stop(w: _Worker) -> None:
    """Ask an idle worker to leave; kill a busy or unresponsive one."""
    if w.process.is_alive() and w.ready and w.task is None:
        with contextlib.suppress(BrokenPipeError, OSError):
            w.conn.send(None)
        w.process.join(timeout=2.0)
    if w.process.is_alive():
        w.process.kill()
    w.process.join()
    w.conn.close()
