"""``furniplan view``, ``validate``, ``check`` and ``export``: work on a plan already written."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.markup import escape

from furniplan import deadline, phase_clock
from furniplan.cli.exit_codes import ExitCode
from furniplan.cli.profiling import run_times

if TYPE_CHECKING:
    from furniplan.plan import Plan
    from furniplan.sim.cup_loads import SegmentLoad
    from furniplan.sim.report import ValidationReport


def view_command(args: argparse.Namespace, console: Console) -> int:
    """Remake the replay page and the figures from a plan file."""
    from furniplan.io.plan_files import load_plan_and_assembly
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
    from furniplan.io.plan_files import load_plan_and_assembly
    from furniplan.sim import validate_plan
    from furniplan.sim.cup_loads import cup_loads

    shown = Console(quiet=True) if getattr(args, "json", False) else console
    with deadline.phase("loading the plan"), phase_clock.timed("load"):
        plan, assembly = load_plan_and_assembly(args.plan, args.blueprint, stored=True)
    replaying = deadline.phase("replaying in MuJoCo")
    with shown.status("replaying the plan in MuJoCo"), replaying, phase_clock.timed("validation"):
        report = validate_plan(plan, assembly, physics=args.physics, fastened=args.fastened)
    shown.print(escape(report.summary()))
    loads = cup_loads(plan, assembly)
    slips = _print_cup_loads(shown, plan, loads)
    ok = report.ok and not (slips and plan.vacuum_kpa is not None)
    if shown is not console:
        cups = {"ok": ok, "cup_loads": [asdict(load) for load in loads]}
        console.print_json(data={**_report_dict(report), **cups, **run_times()})
    return ExitCode.OK if ok else ExitCode.INVALID


def _print_cup_loads(console: Console, plan: Plan, loads: tuple[SegmentLoad, ...]) -> bool:
    """Say how much of each vacuum cup's pull the plan's motion needs; whether some
    segment needs more. That fails a plan made with ``--vacuum``, which promised its
    cups would hold; without it, it is a warning at the vacuum cups are rated at."""
    from furniplan.sim.cup_loads import plan_hold

    if not loads:
        return False
    hold = plan_hold(plan)
    over = sorted((x for x in loads if x.ratio > 1.0), key=lambda x: -x.ratio)
    if not over:
        peak = max(loads, key=lambda x: x.ratio)
        console.print(f"suction: every cup holds its part (at most {peak.ratio:.2f} of its pull)")
        return False
    label = "[yellow]warning:[/]" if plan.vacuum_kpa is None else "[red]not validated:[/]"
    console.print(
        f"{label} suction: {len(over)} of {len(loads)} carried segments need more than "
        f"the cup's vacuum pulls at {hold.vacuum_kpa:g} kPa; the part could slip or drop there:"
    )
    for load in over[:3]:
        console.print(f"  - {escape(load.text(hold))}", soft_wrap=True)
    return True


def check_command(args: argparse.Namespace, console: Console) -> int:
    """Check a plan on the independent code path; exit 0 only when it passes."""
    from furniplan.check import check_plan_file

    shown = Console(quiet=True) if args.json else console
    with shown.status("checking the plan"):
        result = check_plan_file(args.plan, args.blueprint)
    name = escape(str(args.plan))
    if result.ok:
        shown.print(
            f"{name}: OK: the sequence, both arms' joints and collisions "
            f"({result.samples} samples), every grip and hold check"
        )
    else:
        shown.print(f"{name}: INVALID, {len(result.problems)} problem(s):")
        for problem in result.problems:
            shown.print(f"  - {escape(problem)}", soft_wrap=True)
    if args.json:
        console.print_json(
            data={"ok": result.ok, "samples": result.samples, "problems": list(result.problems)}
        )
    return ExitCode.OK if result.ok else ExitCode.INVALID


def _report_dict(report: ValidationReport) -> dict[str, Any]:
    """The verdict and the counts of ``validate --json`` (the findings as ``summary``)."""
    return {
        "ok": report.ok,
        "samples": report.samples,
        "replay_s": round(report.replay_time_s, 3),
        "physics_s": round(report.physics_time_s, 3),
        "collisions": len(report.collisions),
        "pose_errors": sum(not p.ok for p in report.pose_errors),
        "limit_violations": len(report.limit_violations),
        "unstable": len(report.unstable),
        "staged_falls": len(report.staged_falls),
        "errors": list(report.errors),
        "summary": report.summary(),
    }


def export_command(args: argparse.Namespace, console: Console) -> int:
    """Write the plan's programs for a robot cell."""
    from furniplan.io.export import ControllerSettings, export_plan

    with console.status(f"exporting {args.format}"):
        written = export_plan(
            args.plan,
            args.format,
            args.out,
            controllers=ControllerSettings(rate_hz=args.rate, io=args.io),
            blueprint=args.blueprint,
        )
    for path in written:
        console.print(f"wrote {escape(str(path))}")
    return ExitCode.OK
