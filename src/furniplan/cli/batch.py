"""The ``furniplan batch`` sub-command: its parser and what it does.

Exit codes: 0 the batch ran to the end (each assembly's outcome is in the
summary); 1 bad input or option; 130 interrupted by Ctrl-C or SIGTERM (workers
stopped, finished results kept).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console

from furniplan.cli import option_types as opt
from furniplan.cli.exit_codes import ExitCode
from furniplan.cli.plan_args import add_plan_options, add_scale_option, cell_option, options_of
from furniplan.errors import ConfigError


def add_batch_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``batch`` sub-command to ``subparsers`` and return its parser."""
    p = subparsers.add_parser(
        "batch",
        help="plan many assemblies in parallel (local processes or Ray)",
        description="Plan every assembly under PATH... into DIR/<name>/plan.json, with "
        "DIR/summary.csv. Rerunning skips assemblies already done.",
    )
    p.add_argument(
        "paths",
        type=Path,
        nargs="*",
        metavar="PATH",
        help="an assembly folder (mesh files, or an ASAP config.json) or a folder of them",
    )
    p.add_argument("--out", type=opt.out_dir, required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--workers", type=opt.workers, default=None,
        help="parallel tasks (default: the CPUs available)",
    )  # fmt: skip
    p.add_argument("--no-arms", action="store_true", help="stop after the assembly sequence")
    p.add_argument(
        "--timeout",
        type=opt.seconds,
        default=300.0,
        metavar="S",
        help="per assembly (default 300)",
    )
    p.add_argument(
        "--units",
        default="auto",
        choices=["auto", "mm", "cm", "m"],
        help="auto: guessed per assembly (cm for ASAP folders)",
    )
    p.add_argument("--up", default="z", choices=["z", "y", "x"], help="the CAD files' up axis")
    add_scale_option(p)
    p.add_argument("--seed", type=opt.seed, default=0, help="0 to 2**32-1 (default 0)")
    add_plan_options(p)
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="also replan assemblies that timed out or crashed",
    )
    p.add_argument(
        "--ray",
        type=opt.ray_address,
        nargs="?",
        const="local",
        default=None,
        metavar="ADDRESS",
        help="run on Ray: no ADDRESS starts a local one; 'auto' joins the running cluster; "
        "or ray://host:10001",
    )
    return p


def batch_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.batch.lifeline import terminate_as_interrupt
    from furniplan.batch.run import BatchSettings, run_batch

    reclaim_path_from_ray(args)
    if not args.paths:
        raise ConfigError("give at least one PATH: an assembly folder or a folder of them")
    runner: object
    if args.ray is not None:
        from furniplan.batch.ray_runner import RayRunner, import_ray

        import_ray()
        runner = RayRunner(None if args.ray == "local" else args.ray, args.workers)
    else:
        from furniplan.batch.local import LocalRunner

        runner = LocalRunner(args.workers or _cpus())
    with terminate_as_interrupt():  # SIGTERM as Ctrl-C: workers stopped, results kept
        report = run_batch(
            args.paths,
            args.out,
            runner,  # type: ignore[arg-type]
            settings=BatchSettings(
                units=args.units,
                up=args.up,
                arms=not args.no_arms,
                timeout_s=args.timeout,
                seed=args.seed,
                # A batch record keeps a scale only when there is one: records
                # made before --scale stay comparable.
                options=options_of(args)
                | cell_option(args)
                | ({} if args.scale == 1.0 else {"scale": args.scale}),
            ),
            retry_failed=args.retry_failed,
            console=console,
        )
    return ExitCode.INTERRUPTED if report.interrupted else ExitCode.OK


def reclaim_path_from_ray(args: argparse.Namespace) -> None:
    """``--ray data/ --out x``: argparse gives ``data/`` to --ray; it is a PATH, not an address."""
    a = args.ray
    if a is not None and a not in ("local", "auto") and ":" not in a and Path(a).exists():
        args.paths.insert(0, Path(a))
        args.ray = "local"


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def batch_main(argv: Sequence[str] | None = None) -> int:
    """``python -m furniplan.batch``: the sub-command on its own, with the CLI's error handling."""
    from rich.markup import escape

    from furniplan.errors import BlueprintError

    parser = opt.Parser(prog="furniplan")
    add_batch_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["batch", *(sys.argv[1:] if argv is None else argv)])
    try:
        return batch_command(args, Console(highlight=False))
    except (BlueprintError, ConfigError) as e:
        Console(stderr=True).print(f"[bold red]error:[/] {escape(str(e))}", soft_wrap=True)
        return ExitCode.INPUT
