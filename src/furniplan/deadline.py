"""One deadline for a whole command, and the phase the command is in.

The CLI (or a batch task) starts the clock once with ``start``; every phase
names itself with ``phase(...)`` and long loops call ``check()``. Planners
that take their own ``timeout_s`` stop at the earlier of theirs and the
command's (``deadline_for``). The deadline only ever stops work: it never
decides whether a plan exists, so a timeout is ``PlanningTimeout`` (exit 3),
never ``NoPlanPossible``.

State is per process (a batch worker starts its own clock per task).

When furniplan runs as a program (``furniplan ...``, ``python -m furniplan.cli``)
the clock starts when the process did (``process_start``), not when ``main``
runs: the interpreter's start, the imports (trimesh, scipy, rich: about 1 s on
an idle machine, several on a loaded one) and argument parsing all count
against ``--timeout``, as they do for a user timing the command. Only what the
operating system does before the process exists (fork, exec) is outside it.
``main`` called in-process with an argument list starts the clock at the call.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from furniplan.errors import PlanningTimeout


@dataclass(frozen=True)
class Deadline:
    """at_s: ``time.monotonic()`` value at which the command must stop; timeout_s: its length."""

    at_s: float
    timeout_s: float

    def left_s(self) -> float:
        return self.at_s - time.monotonic()

    def passed(self) -> bool:
        return time.monotonic() > self.at_s


# The longest single wait handed to the operating system (poll takes at most ~24 days
# in milliseconds); a longer deadline is waited for in several.
MAX_WAIT_S = 86400.0


def wait_s(seconds: float) -> float:
    """``seconds`` as one wait the operating system accepts: within [0, MAX_WAIT_S]."""
    return min(max(seconds, 0.0), MAX_WAIT_S)


_IMPORTED_AT = time.monotonic()  # fallback for process_start: the first furniplan import


def process_start() -> float:
    """The ``time.monotonic()`` value at which this process started.

    From the process's start time in /proc (clock ticks since boot) and the
    boot-time clock; where either is missing (not Linux), when furniplan was
    first imported. Never later than now.
    """
    now = time.monotonic()
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read()
        # Fields after the command name, which is in parentheses and may hold spaces.
        ticks = int(stat[stat.rindex(b")") + 2 :].split()[19])
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return min(_IMPORTED_AT, now)
    return now - age if age >= 0.0 else min(_IMPORTED_AT, now)


_current: Deadline | None = None
_phases: list[str] = []
_UNFINISHED = "no plan found"
_unfinished = _UNFINISHED


def start(
    timeout_s: float | None, unfinished: str = _UNFINISHED, started_at: float | None = None
) -> Deadline | None:
    """Start the command's clock (None or inf: no deadline); returns it.

    unfinished: what a timeout message says was not achieved ("no plan found").
    started_at: the ``time.monotonic()`` value the command started at (default now;
    ``process_start()`` for a command run as a program).
    """
    global _current, _unfinished
    t0 = time.monotonic() if started_at is None else started_at
    _current = (
        None if timeout_s is None or math.isinf(timeout_s) else Deadline(t0 + timeout_s, timeout_s)
    )
    _unfinished = unfinished
    _phases.clear()
    return _current


def stop() -> None:
    """Forget the command's deadline (tests, and a batch worker between tasks)."""
    start(None)


def current() -> Deadline | None:
    return _current


def passed() -> bool:
    """Whether the command's deadline has passed (False without one)."""
    return _current is not None and _current.passed()


def deadline_for(timeout_s: float) -> float:
    """The ``time.monotonic()`` value a planner given ``timeout_s`` stops at: its own
    limit from now, or the command's, whichever comes first."""
    own = time.monotonic() + timeout_s
    return own if _current is None else min(own, _current.at_s)


@dataclass(eq=False)
class WorkMeter:
    """Work done so far under one termination: validity checks of finished searches."""

    checks: int = 0


@dataclass(frozen=True)
class Termination:
    """When a planner must stop, as one value (OMPL's ``PlannerTerminationCondition``).

    at_s: the ``time.monotonic()`` value to stop at: the earlier of the planner's own
        limit and the command's deadline.
    timeout_s: the user's limit that a timeout message names (the command's when
        there is one).
    budget_checks: the work the planner may do, in validity checks counted from its
        start (None: no bound); work, not seconds, so the answer is the same on a
        loaded machine.
    spent: the work done so far (what finished searches add to it).
    """

    at_s: float
    timeout_s: float
    budget_checks: int | None = None
    spent: WorkMeter = field(default_factory=WorkMeter, compare=False)

    @classmethod
    def within(cls, timeout_s: float, budget_checks: int | None = None) -> Termination:
        """Stop after ``timeout_s`` from now, or at the command's deadline if sooner."""
        limit = timeout_s if _current is None else _current.timeout_s
        return cls(deadline_for(timeout_s), limit, budget_checks)

    def passed(self) -> bool:
        return time.monotonic() > self.at_s

    def left_s(self) -> float:
        return self.at_s - time.monotonic()

    def over_budget(self, checks: int = 0) -> bool:
        """Whether the work spent and ``checks`` more validity checks use up the budget."""
        return self.budget_checks is not None and self.spent.checks + checks >= self.budget_checks

    def timeout(self, tried: str = "") -> PlanningTimeout:
        """The ``PlanningTimeout`` of this termination, naming what was tried."""
        return timeout_error(self.timeout_s, tried)


def current_phase() -> str:
    return _phases[-1] if _phases else "planning"


@contextlib.contextmanager
def phase(name: str) -> Iterator[None]:
    """Name the work inside (``"loading meshes"``) for timeout messages; checks once inside."""
    _phases.append(name)
    try:
        check()
        yield
    finally:
        _phases.pop()


def timeout_error(timeout_s: float | None = None, tried: str = "") -> PlanningTimeout:
    """The ``PlanningTimeout`` of a passed deadline, naming the phase and what was tried."""
    # The user's limit is the command's, whatever share of it a planner was given.
    if _current is not None:
        timeout_s = _current.timeout_s
    elif timeout_s is None:
        timeout_s = float("nan")
    text = f"{_unfinished} in {timeout_s:g} s (time ran out while {current_phase()})"
    if tried:
        text += f"; tried: {tried}"
    return PlanningTimeout(text + "; not proven impossible", current_phase(), tried)


def check(tried: str = "") -> None:
    """Raise ``PlanningTimeout`` when the command's deadline has passed."""
    if passed():
        raise timeout_error(tried=tried)
