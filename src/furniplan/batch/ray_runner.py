"""Running batch tasks on a Ray cluster (the optional extra ``furniplan[ray]``).

One Ray task per assembly. The assembly's files travel with the task and the
plan comes back to the driver, which writes every output: worker nodes need
furniplan installed but no shared file system. At most ``workers`` tasks are in
flight (default: the cluster's CPUs), so a task starts about when it is
submitted and its time limit is counted from then; a task past it is
cancelled with ``ray.cancel(force=True)`` (its worker process is killed) and
reported "timeout". A task whose worker dies is run once more, with a time
limit of its own, then reported "crashed" with the cause.
"""

from __future__ import annotations

import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from furniplan.batch.store import save_log
from furniplan.batch.task import Task, TaskOutput, record, run_task
from furniplan.deadline import wait_s
from furniplan.errors import ConfigError

# On top of the planner's limit: loading, and starting a worker process and
# importing furniplan in it (the first tasks on a node).
KILL_GRACE_S = 10.0
# A task whose worker dies (a node lost, the OOM killer) is run again this many times
# before it is reported "crashed".
RETRIES_ON_DEATH = 1


def _read_files(path: Path) -> dict[str, bytes]:
    """The assembly's own files (a mesh file, or the visible files of its folder)."""
    if path.is_file():
        return {path.name: path.read_bytes()}
    return {
        p.name: p.read_bytes()
        for p in sorted(path.iterdir())
        if p.is_file() and not p.name.startswith(".")
    }


def _remote_plan(task: Task, files: dict[str, bytes], is_folder: bool) -> tuple[TaskOutput, str]:
    """Plan ``task`` on a worker from a copy of its files; returns the output and its log."""
    with tempfile.TemporaryDirectory(prefix="furniplan-") as tmp:
        root = Path(tmp) / (task.path.name if is_folder else "")
        root.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (root / name).write_bytes(data)
        here = root if is_folder else root / task.path.name
        log = Path(tmp) / "log.txt"
        out = run_task(replace(task, path=here), log)
        text = log.read_text(errors="replace") if log.is_file() else ""
    # Report the driver's paths, not the worker's temporary copy.
    reason = out.result.reason.replace(str(here), str(task.path))
    result = replace(out.result, path=str(task.path), reason=reason)
    plan = None if out.plan is None else replace(out.plan, source=str(task.path))
    return TaskOutput(result, plan), text


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "--ray needs Ray: pip install 'furniplan[ray]' (or pip install 'ray>=2.9')"
        ) from None
    return ray


class RayRunner:
    """Runs tasks on the Ray cluster at ``address`` (None: a local one; "auto": the running one).

    When Ray is already initialised in this process, that connection is used.
    """

    def __init__(self, address: str | None, workers: int | None = None) -> None:
        self.address = address
        self.workers = workers

    def run(
        self, tasks: list[Task], out_dir: Path, on_output: Callable[[TaskOutput], None]
    ) -> None:
        ray = import_ray()
        if not ray.is_initialized():
            local = {"include_dashboard": False} if self.address is None else {}
            ray.init(address=self.address, log_to_driver=False, **local)
        # Retried here, not by Ray: a retry gets its own time limit, counted from its start.
        remote = ray.remote(num_cpus=1, max_retries=0)(_remote_plan)
        limit = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        pending = deque(tasks)
        running: dict[Any, tuple[Task, float]] = {}
        try:
            while pending or running:
                while pending and len(running) < limit:
                    t = pending.popleft()
                    ref = remote.remote(t, _read_files(t.path), t.path.is_dir())
                    running[ref] = (t, time.monotonic())
                now = time.monotonic()
                left = min(s + t.timeout_s + KILL_GRACE_S - now for t, s in running.values())
                done, _ = ray.wait(list(running), num_returns=1, timeout=wait_s(left))
                for ref in done:
                    task, start = running.pop(ref)
                    out = self._get(ray, ref, task, start, out_dir)
                    if out is None:
                        pending.appendleft(replace(task, attempt=task.attempt + 1))
                    else:
                        on_output(out)
                now = time.monotonic()
                for ref, (task, start) in list(running.items()):
                    if now - start > task.timeout_s + KILL_GRACE_S:
                        ray.cancel(ref, force=True)
                        del running[ref]
                        reason = (
                            f"cancelled: still running after {task.timeout_s + KILL_GRACE_S:g} s"
                        )
                        on_output(TaskOutput(record(task, "timeout", reason, now - start), None))
        finally:
            for ref in running:
                ray.cancel(ref, force=True)

    @staticmethod
    def _get(ray: Any, ref: Any, task: Task, start: float, out_dir: Path) -> TaskOutput | None:
        """The task's output; None when its worker died on the first attempt (retry it)."""
        try:
            out, log = ray.get(ref)
        except ray.exceptions.RayError as e:
            # A dead worker (WorkerCrashedError), a lost node, or an error outside
            # run_task: the task is reported, the batch goes on.
            died = isinstance(e, _worker_deaths(ray))
            if died and task.attempt < RETRIES_ON_DEATH:
                return None
            first = str(e).strip().splitlines()[0] if str(e) else ""
            reason = f"{type(e).__name__}: {first}"
            if died:
                reason = f"the worker died on each of {task.attempt + 1} tries; last: {reason}"
            return TaskOutput(record(task, "crashed", reason, time.monotonic() - start), None)
        save_log(out_dir, task.name, log)
        return out


def _worker_deaths(ray: Any) -> tuple[type[BaseException], ...]:
    """Ray's errors for a task whose process or node went away (not an error of its own)."""
    x = ray.exceptions
    return (x.WorkerCrashedError, x.NodeDiedError, x.LocalRayletDiedError)
