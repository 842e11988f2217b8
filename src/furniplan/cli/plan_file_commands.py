"""``furniplan view`` and ``furniplan validate``: work on a plan already written."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from furniplan import deadline
from furniplan.cli.exit_codes import ExitCode
from furniplan.io.plan_files import load_plan_and_assembly


def view_command(args: argparse.Namespace, console: Console) -> int:
    """Remake the replay page and the figures from a plan file."""
    from furniplan.io.plan_outputs import check_out_dir, write_outputs

    out = args.out if args.out is not None else Path(args.plan).parent
    check_out_dir(out)
    plan, assembly = load_plan_and_assembly(args.plan, args.blueprint)
    written = write_outputs(plan, assembly, out)
    for path in written.paths:
        console.print(f"wrote {escape(str(path))}")
    return ExitCode.OK


def validate_command(args: argparse.Namespace, console: Console) -> int:
    """Replay a plan in MuJoCo; exit 0 only when it is clean."""
    from furniplan.sim import validate_plan

    with deadline.phase("loading the plan"):
        plan, assembly = load_plan_and_assembly(args.plan, args.blueprint)
    with console.status("replaying the plan in MuJoCo"), deadline.phase("replaying in MuJoCo"):
        report = validate_plan(plan, assembly, physics=args.physics, fastened=args.fastened)
    console.print(escape(report.summary()))
    return ExitCode.OK if report.ok else ExitCode.INVALID


def export_command(args: argparse.Namespace, console: Console) -> int:
    """Write the plan's programs for a robot cell."""
    from furniplan.io.export import export_plan

    with console.status(f"exporting {args.format}"):
        written = export_plan(
            args.plan,
            args.format,
            args.out,
            rate_hz=args.rate,
            io=args.io,
            blueprint=args.blueprint,
        )
    for path in written:
        console.print(f"wrote {escape(str(path))}")
    return ExitCode.OK
