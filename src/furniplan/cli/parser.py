"""The ``furniplan`` command's parser: every sub-command and its options.

A bad option exits 1 (``ExitCode.INPUT``) with the option and its valid range.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from furniplan import __version__
from furniplan.cli import option_types as opt
from furniplan.cli.batch import add_batch_parser
from furniplan.cli.cell_command import add_cell_parser
from furniplan.cli.plan_args import add_plan_options, add_scale_option


def _add_load_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", type=Path, help="folder of STL files, a mesh file, or an ASAP folder")
    p.add_argument("--units", default="auto", choices=["auto", "mm", "cm", "m"])
    p.add_argument("--up", default="z", choices=["z", "y", "x"], help="the CAD file's up axis")
    add_scale_option(p)


def build_parser() -> argparse.ArgumentParser:
    parser = opt.Parser(
        prog="furniplan",
        description="Plan the two-arm robotic assembly of polygonal furniture from its CAD model.",
    )
    parser.add_argument("--version", action="version", version=f"furniplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_planning_parsers(sub)
    _add_plan_file_parsers(sub)
    add_batch_parser(sub)
    add_cell_parser(sub)
    _add_models_parser(sub)
    return parser


def _add_planning_parsers(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """``inspect``, ``plan`` and ``demo``: commands that read an assembly."""
    p = sub.add_parser("inspect", help="show the parts, the contact graph and warnings")
    _add_load_options(p)
    p.add_argument("--json", action="store_true", help="print the same as JSON, for scripts")
    p.add_argument(
        "--cell", type=opt.cell_file, default=None, metavar="FILE",
        help="say which arms of this cell (docs/robot-cell.md) reach each part and the "
        "staging area; default: the paper's two UR5s",
    )  # fmt: skip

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
    p.add_argument("--profile", action="store_true", help="write a cProfile to DIR/plan.prof")

    p = sub.add_parser("demo", help="plan the shipped example table")
    p.add_argument("--out", type=opt.out_dir, default=Path("out/demo"), help="default: out/demo")
    add_plan_options(p)


def _add_plan_file_parsers(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """``view``, ``validate``, ``check`` and ``export``: commands that read a plan.json."""
    moved = "the assembly's files, if moved since planning"
    p = sub.add_parser("view", help="remake the replay page and figures from a plan.json")
    p.add_argument("plan", type=Path)
    p.add_argument("--out", type=opt.out_dir, help="default: the plan's folder")
    p.add_argument("--blueprint", type=Path, help=moved)

    p = sub.add_parser("validate", help="replay a plan.json in MuJoCo and check it")
    p.add_argument("plan", type=Path)
    p.add_argument("--physics", action="store_true", help="also check stability under gravity")
    p.add_argument("--fastened", action="store_true", help="placed parts stay fixed (paper)")
    p.add_argument("--timeout", type=opt.seconds, default=600.0, help="seconds (default 600)")
    p.add_argument("--blueprint", type=Path, help=moved)
    p.add_argument("--json", action="store_true", help="print the verdict as JSON")
    p.add_argument(
        "--profile", action="store_true", help="write a cProfile beside the plan: validate.prof"
    )

    p = sub.add_parser(
        "check", help="check a plan.json on an independent code path (no MuJoCo, no planner)"
    )
    p.add_argument("plan", type=Path)
    p.add_argument("--blueprint", type=Path, help=moved)
    p.add_argument("--json", action="store_true", help="print the verdict as JSON")

    p = sub.add_parser("export", help="write each arm's program for a robot cell from a plan.json")
    p.add_argument("plan", type=Path)
    p.add_argument("--format", required=True, choices=["urscript", "csv", "ros2", "mjcf", "urdf"])
    p.add_argument(
        "--rate", type=opt.rate_hz, default=125.0, metavar="HZ",
        help="sample rate (default 125, a UR5's servo rate; 500 for e-Series)",
    )  # fmt: skip
    p.add_argument("--io", type=opt.existing_file, metavar="FILE", help="JSON map of the I/O pins")
    p.add_argument("--blueprint", type=Path, help=moved)
    p.add_argument("--out", type=opt.out_dir, required=True, help="folder to write the files into")


def _add_models_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("models", help="parametric example furniture")
    msub = p.add_subparsers(dest="models_command", required=True, metavar="ACTION")
    msub.add_parser("list", help="list the models and their options")
    m = msub.add_parser("make", help="write a model as one STL per part (millimetres)")
    m.add_argument("name")
    m.add_argument("out_dir", type=Path)
    m.add_argument("--overwrite", action="store_true")
    m.add_argument("options", nargs="*", metavar="KEY=VALUE", help="model options, e.g. shelves=4")
