"""What each ``furniplan`` sub-command does; ``cli/__init__.py`` only parses and reports errors."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.markup import escape

from furniplan import deadline, phase_clock
from furniplan.cli.exit_codes import ExitCode
from furniplan.cli.plan_file_commands import (
    check_command,
    export_command,
    validate_command,
    view_command,
)
from furniplan.cli.profiling import run_times
from furniplan.errors import ConfigError

if TYPE_CHECKING:  # for annotations only: ``models list`` loads no mesh library
    from furniplan.config import PlanConfig
    from furniplan.geometry.assembly import Assembly
    from furniplan.geometry.contacts import ContactGraph
    from furniplan.output.figure_worker import FigureWorker
    from furniplan.plan import Plan


def batch_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.cli.batch import batch_command as run_batch

    return run_batch(args, console)


REPO_EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def cell_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.cli.cell_command import cell_command as check

    return check(args, console)


def run(args: argparse.Namespace, console: Console) -> int:
    handler = {
        "inspect": inspect_command,
        "plan": plan_command,
        "demo": demo_command,
        "models": models_command,
        "view": view_command,
        "validate": validate_command,
        "check": check_command,
        "export": export_command,
        "batch": batch_command,
        "cell": cell_command,
    }[args.command]
    return handler(args, console)


def _load(args: argparse.Namespace, console: Console) -> tuple[Assembly, ContactGraph]:
    from furniplan.blueprint import load_assembly
    from furniplan.geometry.contacts import analyse_contacts

    with console.status("loading meshes and analysing contacts"):
        with deadline.phase("loading meshes"):
            assembly = load_assembly(args.path, units=args.units, up=args.up, scale=args.scale)
        with deadline.phase("analysing contacts"):
            contacts = analyse_contacts(assembly)
    return assembly, contacts


def print_warnings(console: Console, warnings: tuple[str, ...]) -> None:
    for w in warnings:
        console.print(f"[yellow]warning:[/] {escape(w)}")


def inspect_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.cell.work_reach import reach_dict, work_reach
    from furniplan.cli.inspect_reach import print_reach
    from furniplan.cli.plan_args import cell_of
    from furniplan.output.inspect_report import inspect_dict, print_inspect
    from furniplan.robot.workcell import default_workcell

    cell = cell_of(args) or default_workcell()  # before any work: a cell furniplan cannot use
    assembly, contacts = _load(args, Console(quiet=True) if args.json else console)
    report = inspect_dict(assembly, contacts)
    reach = reach_dict(work_reach(assembly, cell))
    if args.json:
        console.print_json(data={**report, "reach": reach})
        return ExitCode.OK
    print_inspect(console, report)
    print_reach(console, reach)
    print_warnings(console, assembly.warnings + contacts.warnings)
    return ExitCode.OK


def _config(args: argparse.Namespace) -> PlanConfig:
    from furniplan.cli.plan_args import options_of
    from furniplan.plan_options import plan_config

    return plan_config(options_of(args), seed=args.seed, timeout_s=args.timeout)


def plan_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.cli.plan_args import cell_of
    from furniplan.io.plan_outputs import check_out_dir

    quiet = args.quiet or args.json
    shown = Console(quiet=True) if quiet else console
    if args.out is not None:
        check_out_dir(args.out)  # before any work: a folder furniplan may not write into
    cell = cell_of(args)  # before any work: a cell file furniplan cannot use
    assembly, contacts = _load(args, shown)
    # The figures' modules load on another core while the plan is made.
    figures = None if args.out is None else _figure_worker(assembly)
    try:
        return _plan_and_write(args, console, shown, (assembly, contacts), (cell, figures))
    finally:
        if figures is not None:
            figures.close()


def _figure_worker(assembly: Assembly) -> FigureWorker:
    from furniplan.output.figure_worker import FigureWorker

    return FigureWorker(assembly)


def _plan_and_write(
    args: argparse.Namespace,
    console: Console,
    shown: Console,
    loaded: tuple[Assembly, ContactGraph],
    extras: tuple[Any, FigureWorker | None],
) -> int:
    """``plan_command`` once the assembly is loaded: plan it, print, write the files."""
    from furniplan.output.summary import print_summary, summary_dict
    from furniplan.pipeline import Found, Site, check_payload_at, plan_arms, sequence_only_plan
    from furniplan.sequence.memo import SequenceMemo
    from furniplan.sequence.planner import plan_disassembly

    (assembly, contacts), (cell, figures) = loaded, extras
    print_warnings(shown, assembly.warnings + contacts.warnings)
    config = _config(args)
    cover = None
    if not args.no_arms:
        from furniplan.two_arm.graspable import check_graspable

        check_payload_at(assembly, config, Site(cell, args.staging))  # no order lightens a part
        with shown.status("checking every part has a grasp"):
            cover = check_graspable(assembly, config, cell=cell)
    memo = SequenceMemo()  # the first sequence's work, for the orders planned after it
    with shown.status("planning the assembly sequence"), deadline.phase("planning the sequence"):
        sequence = plan_disassembly(assembly, config, contacts=contacts, memo=memo)
    if args.no_arms:
        plan = sequence_only_plan(assembly, sequence, config)
    else:
        site = Site(cell, args.staging)
        with shown.status("planning both arms"), deadline.phase("planning both arms"):
            plan = plan_arms(assembly, sequence, config, contacts, site, Found(cover, memo))
    with phase_clock.timed("outputs"):
        print_summary(shown, plan)
        if args.out is not None:
            _write(shown, plan, assembly, args.out, figures)
            _keep(assembly, args)
    if args.json:
        console.print_json(data={**summary_dict(plan), **run_times()})
    return ExitCode.OK


def _write(
    shown: Console, plan: Plan, assembly: Assembly, out: Path, figures: FigureWorker | None = None
) -> None:
    from furniplan.io.plan_outputs import write_outputs

    with shown.status("writing plan.json, plan.html and figures"):
        written = write_outputs(plan, assembly, out, figures)
    for path in written.paths:
        shown.print(f"wrote {escape(str(path))}")
    if written.skipped:
        err = Console(stderr=True, highlight=False)
        err.print(
            f"[yellow]warning:[/] the time limit passed; {', '.join(written.skipped)} "
            "not drawn (plan.json and plan.html are written; `furniplan view` draws them)"
        )


def _keep(assembly: Assembly, args: argparse.Namespace) -> None:
    """Keep the assembly in the cache, as reading the plan back asks for it (with the
    units it names: a guess of ``--units auto`` would add its warning)."""
    from furniplan.blueprint import store_assembly

    if args.units != "auto":
        store_assembly(assembly, Path(args.path), (args.units, args.up, args.scale))


def demo_command(args: argparse.Namespace, console: Console) -> int:
    """Plan the shipped table (generated afresh when the examples folder is absent)."""
    table_dir = REPO_EXAMPLES / "table"
    with tempfile.TemporaryDirectory() as tmp:
        if not table_dir.is_dir():
            from furniplan.models import write_model

            table_dir = Path(tmp) / "table"
            write_model("table", table_dir)
        console.print(f"demo: planning the example table in {table_dir}")
        from furniplan.cli.parser import build_parser

        # The plan command's own defaults, so the demo is exactly what a user would run.
        ns = build_parser().parse_args(
            ["plan", str(table_dir), "--units", "mm", "--orientation", args.orientation,
             "--tool", args.tool, "--cup", f"{args.cup:g}", "--strategy", args.strategy,
             "--contact-rule", args.contact_rule, "--timeout", "900", "--out", str(args.out)]
            + ([] if args.cell is None else ["--cell", str(args.cell)])
        )  # fmt: skip
        deadline.start(ns.timeout)
        try:
            code = plan_command(ns, console)
        finally:
            deadline.stop()
        if code != ExitCode.OK:
            return code
        console.print("demo: proving the plan in MuJoCo")
        code = validate_command(
            argparse.Namespace(
                plan=args.out / "plan.json", blueprint=table_dir, physics=True, fastened=True
            ),
            console,
        )
    page = Path(args.out / "plan.html").absolute()  # the name, not the set it links to now
    console.print(f"demo: open {page} in a browser to watch the plan")
    return code


def models_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.models import MODELS, write_model

    if args.models_command == "list":
        for model in MODELS.values():
            console.print(f"[bold]{model.name}[/]: {escape(model.summary)}")
            for opt, (typ, default, help_) in model.options.items():
                console.print(f"    {opt}={default!r} ({typ.__name__}): {escape(help_)}")
        return ExitCode.OK
    spec = MODELS.get(args.name)
    if spec is None:
        raise ConfigError(f"unknown model {args.name!r}; models are: {', '.join(MODELS)}")
    options = {}
    for item in args.options:
        key, sep, value = item.partition("=")
        if not sep or key not in spec.options:
            raise ConfigError(
                f"model option {item!r} is not KEY=VALUE with a known key; "
                f"{spec.name} takes: {', '.join(spec.options) or 'no options'}"
            )
        typ = spec.options[key][0]
        try:
            options[key] = typ(value)
        except ValueError:
            raise ConfigError(f"model option {key}={value!r}: expected {typ.__name__}") from None
    paths = write_model(args.name, args.out_dir, overwrite=args.overwrite, **options)
    console.print(f"wrote {len(paths)} parts of '{args.name}' to {args.out_dir}")
    return ExitCode.OK
