"""The exit codes of the ``furniplan`` command: the one list every sub-command uses."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What a ``furniplan`` process's exit status means."""

    OK = 0
    """Success; for ``batch``, the batch ran to its end (each outcome is in the summary)."""
    INPUT = 1
    """Bad input or option: the message names the file, part or option and what to do."""
    NO_PLAN = 2
    """"No Plan Possible", proven under the current rules."""
    TIMEOUT = 3
    """No plan found within ``--timeout`` or the sampling budgets (not proven impossible)."""
    INVALID = 4
    """``validate`` or ``check`` found the plan invalid."""
    INTERRUPTED = 130
    """Interrupted (Ctrl-C); nothing half-written was left behind."""
