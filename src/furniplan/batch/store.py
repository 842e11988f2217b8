"""A batch's output folder: ``<out>/<name>/plan.json`` and ``result.json`` per assembly.

``result.json`` is written last and atomically, so its presence means the
assembly is finished; resuming reads it to skip what is done.
"""

from __future__ import annotations

import json
from pathlib import Path

from furniplan.batch.task import Result, Task, TaskOutput
from furniplan.io.plan_json import write_plan
from furniplan.output.files import write_atomic
from furniplan.plan import Plan

RESULT_NAME, PLAN_NAME, LOG_NAME = "result.json", "plan.json", "log.txt"
# Outcomes that another run with the same settings would repeat; others are retried.
FINAL_STATUSES = ("planned", "no-plan", "budget", "bad-input")


def job_dir(out_dir: Path, name: str) -> Path:
    return out_dir / name


def read_result(out_dir: Path, name: str) -> Result | None:
    """The stored record of ``name``, or None when there is none (or it is unreadable)."""
    try:
        data = json.loads((job_dir(out_dir, name) / RESULT_NAME).read_text())
        return Result.from_dict(data)
    except (OSError, ValueError, TypeError, KeyError):
        return None


def is_done(out_dir: Path, task: Task, retry_failed: bool) -> Result | None:
    """The stored record when ``task`` needs no planning, else None.

    A record counts when it was made with the same arms, units, seed and plan
    options (orientation, tool, cup, strategy, contact rule) and its plan file
    (if planned) is present; timeouts and crashes count unless
    ``retry_failed``, a timeout also not when the new time limit is longer.
    """
    r = read_result(out_dir, task.name)
    if r is None or r.arms != task.arms or r.units != task.units:
        return None
    if r.seed != task.seed or (r.options or {}) != dict(task.options):
        return None
    if r.status == "planned" and not (job_dir(out_dir, task.name) / PLAN_NAME).is_file():
        return None
    if retry_failed and r.status not in FINAL_STATUSES:
        return None
    if r.status == "timeout" and r.timeout_s < task.timeout_s:
        return None  # given more time now
    return r


def save(out_dir: Path, output: TaskOutput) -> None:
    """Write the plan (a no-plan record when planning proved there is none), then the result.

    The earlier result goes first: a batch killed while saving leaves the task
    without a record, so the next run plans it again, never a new plan under an
    old record.
    """
    r = output.result
    folder = job_dir(out_dir, r.name)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RESULT_NAME).unlink(missing_ok=True)
    plan = output.plan
    if plan is None and r.status == "no-plan":
        plan = Plan(
            status="no-plan",
            assembly=Path(r.path).stem if Path(r.path).is_file() else Path(r.path).name,
            source=r.path,
            arm_model="",
            T_world_base={},
            disassembly=None,
            reason=r.reason,
        )
    if plan is not None:
        write_plan(plan, folder / PLAN_NAME)
    else:
        (folder / PLAN_NAME).unlink(missing_ok=True)  # a stale plan from an earlier run
    log = folder / LOG_NAME
    if log.is_file() and log.stat().st_size == 0:  # left by a worker that was killed
        log.unlink()
    write_atomic(folder / RESULT_NAME, json.dumps(r.to_dict(), indent=1))


def save_log(out_dir: Path, name: str, text: str) -> None:
    if text:
        write_atomic(job_dir(out_dir, name) / LOG_NAME, text)
