"""Planning one assembly of a batch, in whatever process runs it.

``run_task`` never raises for a planning outcome: bad input, no plan, the
planner's own timeout and unexpected exceptions all become a ``Result``. Only a
process that dies (or is killed) leaves no ``Result``; the runner reports it.

Test-only fault injection, so tests can exercise crashes and hard timeouts
with real worker processes: the batch driver reads the environment variables
``FURNIPLAN_TEST_CRASH``, ``FURNIPLAN_TEST_CRASH_ONCE`` and
``FURNIPLAN_TEST_HANG`` (comma-separated assembly names) and marks the
matching tasks; a marked task's worker then kills itself with SIGSEGV (on
every attempt, or on the first only), or sleeps forever, before planning.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import time
import traceback
from collections.abc import Iterator
from dataclasses import asdict, dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

from furniplan import deadline, phase_clock
from furniplan.plan import Plan

# "budget": a sampling budget (counted in checks) cut the search: not proven, and the
# same answer on any machine, unlike "timeout".
STATUSES = ("planned", "no-plan", "budget", "bad-input", "timeout", "crashed")
FAULT_ENV = {
    "crash": "FURNIPLAN_TEST_CRASH",
    "crash-once": "FURNIPLAN_TEST_CRASH_ONCE",
    "hang": "FURNIPLAN_TEST_HANG",
}


@dataclass(frozen=True)
class Task:
    """What a worker needs to plan one assembly.

    timeout_s: the planner's time limit (the runner kills the task a little later).
    fault: "" normally; "crash", "crash-once" or "hang" only under the test hook above.
    options: the plan options (``plan_options.OPTION_NAMES``) as sorted pairs.
    attempt: 0, or how many times the task ran before on a worker that died.
    """

    name: str
    path: Path
    units: str
    up: str = "z"
    arms: bool = True
    timeout_s: float = 300.0
    seed: int = 0
    fault: str = ""
    options: tuple[tuple[str, Any], ...] = ()
    attempt: int = 0


@dataclass(frozen=True)
class Result:
    """The record of one assembly's planning, as written to ``result.json``.

    status: one of STATUSES. reason: why it is not "planned" ("" when it is).
    parts: the number of parts (None when not loaded).
    sequence_s, arm_s: planner time of the sequence and two-arm stages, seconds
        (None when the stage did not finish). total_s: the whole task's wall time.
    nodes: search nodes expanded by the sequence planner (None without a sequence).
    phase_s: the task's wall seconds per phase (``phase_clock.PHASES`` and "other"),
        whatever its outcome (None when unknown: killed, or an older record).
    peak_rss_mb: the worker's peak resident memory when the task ended, MiB (the
        process's peak so far: an upper bound for this task; None when unknown).
    arms, units, timeout_s, seed, options: the settings it was planned with
        (resuming compares them).
    """

    name: str
    path: str
    status: str
    reason: str = ""
    parts: int | None = None
    sequence_s: float | None = None
    arm_s: float | None = None
    total_s: float = 0.0
    nodes: int | None = None
    phase_s: dict[str, float] | None = None
    peak_rss_mb: float | None = None
    arms: bool = True
    units: str = "auto"
    timeout_s: float = 300.0
    seed: int = 0
    options: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Result:
        return cls(**{k: d[k] for k in cls.__dataclass_fields__ if k in d})


@dataclass(frozen=True, eq=False)
class TaskOutput:
    """A finished task: its record and, when there is one, the plan to write."""

    result: Result
    plan: Plan | None


def record(task: Task, status: str, reason: str, total_s: float = 0.0) -> Result:
    """A record of ``task`` made by hand: for a timeout or crash, and as a base to fill in."""
    return Result(
        name=task.name,
        path=str(task.path),
        status=status,
        reason=reason,
        total_s=total_s,
        arms=task.arms,
        units=task.units,
        timeout_s=task.timeout_s,
        seed=task.seed,
        options=dict(task.options),
    )


def run_task(task: Task, log_path: Path | None = None) -> TaskOutput:
    """Plan ``task``; its output (C and Python, stdout and stderr) goes to ``log_path``."""
    with _output_to(log_path):
        return _plan(task)


def _plan(task: Task) -> TaskOutput:
    from furniplan.cell import cell_from_dict
    from furniplan.errors import (
        BlueprintError,
        BudgetExhausted,
        ConfigError,
        NoPlanPossible,
        PlanningTimeout,
    )
    from furniplan.pipeline import Site, plan_path, sequence_path
    from furniplan.plan_options import plan_config

    _inject_fault(task.fault, task.attempt)
    t0 = time.perf_counter()
    phase_clock.start()  # with t0: the phases add up to the task's wall time
    base = record(task, "planned", "")
    deadline.start(task.timeout_s)  # one deadline for the task, as for `furniplan plan`
    try:
        options = dict(task.options)
        cell = None if "cell" not in options else cell_from_dict(json.loads(options["cell"]))
        config = plan_config(options, seed=task.seed, timeout_s=task.timeout_s)
        scale = float(options.get("scale", 1.0))
        run = partial(plan_path, site=Site(cell)) if task.arms else sequence_path
        outcome = run(task.path, units=task.units, up=task.up, scale=scale, config=config)
    except (BlueprintError, ConfigError) as e:
        return TaskOutput(_done(base, t0, status="bad-input", reason=str(e)), None)
    except NoPlanPossible as e:
        return TaskOutput(_done(base, t0, status="no-plan", reason=str(e)), None)
    except BudgetExhausted as e:
        return TaskOutput(_done(base, t0, status="budget", reason=str(e)), None)
    except PlanningTimeout as e:
        return TaskOutput(_done(base, t0, status="timeout", reason=str(e)), None)
    except Exception as e:  # a bug, or MemoryError: reported, never fatal to the batch
        traceback.print_exc()
        return TaskOutput(
            _done(base, t0, status="crashed", reason=f"{type(e).__name__}: {e}"), None
        )
    finally:
        deadline.stop()
    plan = outcome.plan
    seq = plan.disassembly
    times = {} if seq is None else seq.stats.time_s
    result = _done(
        base,
        t0,
        status="planned" if plan.status == "planned" else "no-plan",
        reason=plan.reason,
        parts=len(outcome.assembly.parts),
        sequence_s=sum(times.get(k, 0.0) for k in _SEQUENCE_PHASES) if seq else None,
        arm_s=plan.stats.get("planning_time_s") if task.arms else None,
        nodes=None if seq is None else seq.stats.nodes_expanded,
    )
    return TaskOutput(result, plan)


# The sequence planner's top-level phases (its other times are parts of "search").
_SEQUENCE_PHASES = ("orientation", "contacts", "collision_world", "search")


def _done(base: Result, t0: float, **fields: Any) -> Result:
    from furniplan.memory import peak_rss_mb

    split = phase_clock.split().to_dict()
    total_s = time.perf_counter() - t0  # at the split, so that the phases add up to it
    return replace(base, total_s=total_s, peak_rss_mb=peak_rss_mb(), phase_s=split, **fields)


def fault_for(name: str) -> str:
    """The test fault the environment asks for assembly ``name`` ("" for none)."""
    for fault, var in FAULT_ENV.items():
        if name in os.environ.get(var, "").split(","):
            return fault
    return ""


def _inject_fault(fault: str, attempt: int) -> None:
    if fault == "crash" or (fault == "crash-once" and attempt == 0):
        os.kill(os.getpid(), signal.SIGSEGV)
    elif fault == "hang":
        while True:
            time.sleep(60.0)


@contextlib.contextmanager
def _output_to(log_path: Path | None) -> Iterator[None]:
    """Send fds 1 and 2 to ``log_path`` (deleted if left empty), so workers never
    write over the batch's progress bar."""
    if log_path is None:
        yield
        return
    log_path.parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:
        with open(log_path, "wb") as log:
            os.dup2(log.fileno(), 1)
            os.dup2(log.fileno(), 2)
            try:
                yield
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
    finally:
        os.close(saved[0])
        os.close(saved[1])
        if log_path.is_file() and log_path.stat().st_size == 0:
            log_path.unlink()
