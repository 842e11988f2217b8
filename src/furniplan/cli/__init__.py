"""The ``furniplan`` command: ``main`` parses (``parser.py``), runs the sub-command
(``commands.py`` and the modules it names) and turns errors into exit codes
(``ExitCode``: 0 success; 1 bad input or option, the message says what to do;
2 "No Plan Possible", proven; 3 no plan found within the time limit or the
sampling budgets, not proven impossible; 4 ``validate`` or ``check``
found the plan invalid; 130 interrupted).

Imports inside the package run one way, each module importing only those after
it: ``__init__``, ``commands``, ``plan_file_commands``, ``parser``, ``batch``,
``plan_args``, ``option_types``, ``exit_codes``, ``profiling``.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from rich.console import Console
from rich.markup import escape

from furniplan import deadline, phase_clock
from furniplan.cli.exit_codes import ExitCode
from furniplan.cli.parser import build_parser
from furniplan.cli.profiling import profile_path, profiled, run_times
from furniplan.errors import (
    BlueprintError,
    BudgetExhausted,
    ConfigError,
    NoPlanPossible,
    PlanningTimeout,
)

__all__ = ["ExitCode", "build_parser", "main"]

# Commands whose --timeout is one deadline for the whole command (batch's is per
# assembly), and what a timeout leaves undone.
_TIMED = {"plan": "no plan found", "validate": "the plan was not checked to the end"}


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; argv None: the program's own arguments (``sys.argv``).

    Run as a program (argv None), the command's --timeout counts from the
    process's start, imports included, and a timed command (``plan``,
    ``validate``) ends the process as soon as its output is flushed: the
    interpreter's teardown of the native libraries (coal, MuJoCo, OMPL) took
    1.5 s on a loaded machine, past the deadline. Called with an argument list
    (tests, other Python code), the clock starts at the call and main returns.
    """
    program = argv is None
    started_at = deadline.process_start() if program else None
    args = build_parser().parse_args(argv)
    code = _run(args, started_at)
    if program and args.command in _TIMED:
        _exit_now(code)
    return code


def _exit_now(code: int) -> NoReturn:
    """End the process with ``code`` once stdout, stderr and the logs are flushed.

    Every output file is complete by now (written under a temporary name, then
    renamed); only the interpreter's teardown is skipped.
    """
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def _run(args: argparse.Namespace, started_at: float | None) -> int:
    if args.command in _TIMED:
        deadline.start(args.timeout, _TIMED[args.command], started_at)
    else:
        deadline.stop()
    phase_clock.start(started_at)
    console = Console(stderr=False, highlight=False)
    err = Console(stderr=True, highlight=False)
    try:
        from furniplan.cli import commands

        with profiled(profile_path(args)):
            return commands.run(args, console)
    except (BlueprintError, ConfigError) as e:
        err.print(f"[bold red]error:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        return _refused(args, console, "bad-input", e, ExitCode.INPUT)
    except NoPlanPossible as e:
        err.print(f"[bold red]No Plan Possible:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        return _refused(args, console, "no-plan", e, ExitCode.NO_PLAN)
    except PlanningTimeout as e:
        what = "no plan" if args.command != "validate" else "not validated"
        err.print(f"[bold yellow]{what}:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        status = "budget" if isinstance(e, BudgetExhausted) else "timeout"
        return _refused(args, console, status, e, ExitCode.TIMEOUT)
    except KeyboardInterrupt:
        err.print("interrupted; nothing half-written was left behind")
        return ExitCode.INTERRUPTED
    finally:
        deadline.stop()  # the deadline is the command's: a caller in-process goes on without it


def _refused(
    args: argparse.Namespace, console: Console, status: str, e: Exception, code: ExitCode
) -> ExitCode:
    """``code``; under ``--json``, first the refusal for scripts on stdout, with where
    the time went (the message itself went to stderr)."""
    if getattr(args, "json", False):
        console.print_json(data={"status": status, "reason": str(e), **run_times()})
    return code


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "add_batch_parser": "furniplan.cli.batch",
    "batch_command": "furniplan.cli.batch",
    "batch_main": "furniplan.cli.batch",
    "reclaim_path_from_ray": "furniplan.cli.batch",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
