"""The ``furniplan`` command.

Exit codes: 0 success; 1 bad input or option (the message says what to do);
2 "No Plan Possible" (proven); 3 no plan found within the time limit or the
sampling budgets (not proven impossible); 4 ``validate`` found the plan
invalid; 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from rich.console import Console
from rich.markup import escape

from furniplan import __version__, deadline
from furniplan import option_types as opt
from furniplan.batch.command import add_batch_parser
from furniplan.errors import BlueprintError, ConfigError, NoPlanPossible, PlanningTimeout
from furniplan.plan_options import add_plan_options

EXIT_OK, EXIT_INPUT, EXIT_NO_PLAN, EXIT_TIMEOUT = 0, 1, 2, 3


def _add_load_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", type=Path, help="folder of STL files, a mesh file, or an ASAP folder")
    p.add_argument("--units", default="auto", choices=["auto", "mm", "cm", "m"])
    p.add_argument("--up", default="z", choices=["z", "y", "x"], help="the CAD file's up axis")


def build_parser() -> argparse.ArgumentParser:
    parser = opt.Parser(
        prog="furniplan",
        description="Plan the two-arm robotic assembly of polygonal furniture from its CAD model.",
    )
    parser.add_argument("--version", action="version", version=f"furniplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("inspect", help="show the parts, the contact graph and warnings")
    _add_load_options(p)

    p = sub.add_parser("plan", help="plan the assembly")
    _add_load_options(p)
    p.add_argument("--no-arms", action="store_true", help="stop after the assembly sequence")
    add_plan_options(p)
    p.add_argument("--seed", type=opt.seed, default=0, help="0 to 2**32-1 (default 0)")
    p.add_argument(
        "--timeout", type=opt.seconds, default=300.0,
        help="seconds for the whole command (default 300)",
    )  # fmt: skip
    p.add_argument(
        "--out", type=opt.out_dir,
        help="write plan.json, plan.html and PNG figures into this folder",
    )  # fmt: skip
    p.add_argument("--staging", type=opt.existing_file, help="JSON file of the parts' start poses")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")

    p = sub.add_parser("demo", help="plan the shipped example table")
    p.add_argument("--out", type=opt.out_dir, default=Path("out/demo"), help="default: out/demo")
    add_plan_options(p)

    p = sub.add_parser("view", help="remake the replay page and figures from a plan.json")
    p.add_argument("plan", type=Path)
    p.add_argument("--out", type=opt.out_dir, help="default: the plan's folder")
    p.add_argument("--blueprint", type=Path, help="the assembly's files, if moved since planning")

    p = sub.add_parser("validate", help="replay a plan.json in MuJoCo and check it")
    p.add_argument("plan", type=Path)
    p.add_argument("--physics", action="store_true", help="also check stability under gravity")
    p.add_argument("--fastened", action="store_true", help="placed parts stay fixed (paper)")
    p.add_argument("--timeout", type=opt.seconds, default=600.0, help="seconds (default 600)")
    p.add_argument("--blueprint", type=Path, help="the assembly's files, if moved since planning")

    p = sub.add_parser("export", help="write each arm's program for a robot cell from a plan.json")
    p.add_argument("plan", type=Path)
    p.add_argument("--format", required=True, choices=["urscript", "csv", "ros2", "mjcf"])
    p.add_argument(
        "--rate", type=opt.rate_hz, default=125.0, metavar="HZ",
        help="sample rate (default 125, a UR5's servo rate; 500 for e-Series)",
    )  # fmt: skip
    p.add_argument("--io", type=opt.existing_file, metavar="FILE", help="JSON map of the I/O pins")
    p.add_argument("--blueprint", type=Path, help="the assembly's files, if moved since planning")
    p.add_argument("--out", type=opt.out_dir, required=True, help="folder to write the files into")

    add_batch_parser(sub)

    p = sub.add_parser("models", help="parametric example furniture")
    msub = p.add_subparsers(dest="models_command", required=True, metavar="ACTION")
    msub.add_parser("list", help="list the models and their options")
    m = msub.add_parser("make", help="write a model as one STL per part (millimetres)")
    m.add_argument("name")
    m.add_argument("out_dir", type=Path)
    m.add_argument("--overwrite", action="store_true")
    m.add_argument("options", nargs="*", metavar="KEY=VALUE", help="model options, e.g. shelves=4")
    return parser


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
    console = Console(stderr=False, highlight=False)
    err = Console(stderr=True, highlight=False)
    try:
        from furniplan import commands

        return commands.run(args, console)
    except (BlueprintError, ConfigError) as e:
        err.print(f"[bold red]error:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        return EXIT_INPUT
    except NoPlanPossible as e:
        err.print(f"[bold red]No Plan Possible:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        return EXIT_NO_PLAN
    except PlanningTimeout as e:
        what = "no plan" if args.command != "validate" else "not validated"
        err.print(f"[bold yellow]{what}:[/] {escape(str(e))}", markup=True, soft_wrap=True)
        return EXIT_TIMEOUT
    except KeyboardInterrupt:
        err.print("interrupted; nothing half-written was left behind")
        return 130
    finally:
        deadline.stop()  # the deadline is the command's: a caller in-process goes on without it


if __name__ == "__main__":
    sys.exit(main())
