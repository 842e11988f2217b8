"""Where a command's time goes: wall seconds per phase.

A stage reports its work with ``with phase_clock.timed("grasps"):`` where it is
called (or ``@phase_clock.timed("grasps")`` on the function doing it). Phases
nest and count exclusively: while an inner phase runs, only it is charged, so
the grasp search inside the arm planner counts as "grasps", not as "arms", and
the phases plus "other" (what no phase claims: interpreter start, imports,
argument parsing) add up to the command's wall time.

The clock only measures: nothing reads it to decide anything, so the same
input gives the same plan however the time is spent.

State is per process, like the deadline's: the CLI (or a batch task) calls
``start`` once, and ``split`` reads the seconds so far.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

# The phases every split reports, in the pipeline's order (others are kept too).
PHASES = (
    "load",
    "contacts",
    "sequence",
    "grasps",
    "staging",
    "arms",
    "timing",
    "outputs",
    "validation",
)
OTHER = "other"


@dataclass(frozen=True)
class PhaseSplit:
    """seconds: phase → exclusive wall seconds, every name of ``PHASES`` then any
    other phase timed, then ``OTHER``; wall_s: since ``start``. They add up."""

    seconds: dict[str, float] = field(default_factory=dict)
    wall_s: float = 0.0

    def to_dict(self) -> dict[str, float]:
        """Rounded to the millisecond, for JSON summaries."""
        return {name: round(s, 3) for name, s in self.seconds.items()}

    def text(self, least_share: float = 0.05) -> str:
        """The phases taking at least ``least_share`` of the wall time, largest first
        ("arms 12.1 s, grasps 6.0 s")."""
        big = [(s, n) for n, s in self.seconds.items() if s >= least_share * self.wall_s > 0]
        return ", ".join(f"{n} {s:.1f} s" for s, n in sorted(big, reverse=True))


_started_at = time.monotonic()
_totals: dict[str, float] = {}
# The phases open now, innermost last, each with when its current stretch began.
_open: list[list] = []


def start(started_at: float | None = None) -> None:
    """Zero the clock; ``started_at``: the ``time.monotonic()`` value the command
    began at (default now; ``deadline.process_start()`` for a program)."""
    global _started_at
    _started_at = time.monotonic() if started_at is None else started_at
    _totals.clear()
    _open.clear()


@contextlib.contextmanager
def timed(name: str) -> Iterator[None]:
    """Charge the wall time inside to phase ``name`` (and not to the phase around it)."""
    now = time.monotonic()
    if _open:
        _charge(_open[-1], now)
    _open.append([name, now])
    try:
        yield
    finally:
        now = time.monotonic()
        _charge(_open.pop(), now)
        if _open:
            _open[-1][1] = now


def _charge(stretch: list, now: float) -> None:
    name, began = stretch
    _totals[name] = _totals.get(name, 0.0) + now - began


def split() -> PhaseSplit:
    """The seconds so far (a phase still open counts up to now)."""
    now = time.monotonic()
    seconds = {name: 0.0 for name in PHASES} | _totals
    if _open:
        name, began = _open[-1]
        seconds[name] = seconds.get(name, 0.0) + now - began
    wall = now - _started_at
    seconds[OTHER] = max(0.0, wall - sum(seconds.values()))
    return PhaseSplit(seconds, wall)
