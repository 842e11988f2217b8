"""``furniplan cell suggest BLUEPRINT --arm MODEL [--out FILE]``: the best base poses
of ``cell/suggest.py``'s search, their scores, the best as a cell file; when no base
pose reaches everything, the UR models that would."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.cli.exit_codes import ExitCode
from furniplan.cli.plan_args import add_scale_option
from furniplan.errors import ConfigError

if TYPE_CHECKING:
    from furniplan.cell.suggest import BaseScore, Suggestion

_CELL_SUFFIXES = (".yaml", ".yml", ".json")


def add_suggest_parser(csub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    c = csub.add_parser("suggest", help="propose base poses that reach the furniture")
    c.add_argument("path", type=Path, help="folder of STL files, a mesh file, or an ASAP folder")
    c.add_argument(
        "--arm", required=True, metavar="MODEL",
        help="the UR model of both arms: ur3 ur3e ur5 ur5e ur7e ur10 ur10e ur12e ur16e",
    )  # fmt: skip
    c.add_argument("--units", default="auto", choices=["auto", "mm", "cm", "m"])
    c.add_argument("--up", default="z", choices=["z", "y", "x"], help="the CAD file's up axis")
    add_scale_option(c)
    c.add_argument("--out", type=_cell_out, help="write the best as a cell file (.yaml or .json)")


def _cell_out(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in _CELL_SUFFIXES:
        raise argparse.ArgumentTypeError(
            f"{text}: a cell file is named .yaml, .yml or .json; give such a name"
        )
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder; give the cell file's name")
    return path


def suggest_command(args: argparse.Namespace, console: Console) -> int:
    from furniplan.blueprint import load_assembly
    from furniplan.cell.suggest import DISTANCES_M, models_that_work, suggest_bases, targets_of
    from furniplan.robot.arm import arm_model
    from furniplan.robot.reach_models import model_label

    model = arm_model(args.arm).name  # a ConfigError lists the models
    if args.out is not None and not args.out.parent.is_dir():
        raise ConfigError(f"--out {args.out}: no folder {args.out.parent}; create it first")
    assembly = load_assembly(args.path, units=args.units, up=args.up, scale=args.scale)
    targets = targets_of(assembly)
    found = suggest_bases(targets, model)
    label = model_label(model)
    console.print(
        f"{escape(assembly.name)}: {found.parts} parts, {found.spots} staging spots; two "
        f"{label} on the floor at (±d, 0, h), facing each other"
    )
    if not found.best:
        raise ConfigError(
            f"{assembly.name}: its footprint leaves no room for two {label} bases within "
            f"{DISTANCES_M[-1]:g} m of its centre; check the units (--units)"
        )
    console.print(_scores_table(found))
    if found.works:
        best = found.best[0]
        console.print(
            f"best: bases at (±{best.distance_m:.2f}, 0, {best.height_m:.2f}) m: both arms "
            f"reach every part, and A {best.spots[0]}, B {best.spots[1]} staging spots"
        )
        if args.out is not None:
            _write_cell(args.out, model, found.best[0])
            console.print(f"wrote {escape(str(args.out))}", soft_wrap=True)
        return ExitCode.OK
    others = models_that_work(targets, skip=(model,))
    err = Console(stderr=True, highlight=False)
    err.print(escape(_no_pose_text(found.parts, label, others)), soft_wrap=True)
    return ExitCode.NO_PLAN


def _scores_table(found: Suggestion) -> Table:
    table = Table("rank", "bases x (m)", "pedestal (m)", "parts both reach", "spots A/B",
                  "spare reach (m)", "score")  # fmt: skip
    for k, s in enumerate(found.best):
        spare = "—" if s.spare_m == float("inf") else f"{s.spare_m:.2f}"
        table.add_row(
            str(k + 1), f"±{s.distance_m:.2f}", f"{s.height_m:.2f}",
            f"{s.parts} of {found.parts}", "/".join(map(str, s.spots)), spare, str(s.score),
        )  # fmt: skip
    return table


def _no_pose_text(parts: int, label: str, others: tuple[Suggestion, ...]) -> str:
    from furniplan.robot.reach_models import model_label

    head = f"no base pose of two {label} reaches all {parts} parts with both arms"
    if not others:
        return (
            f"{head}, and no UR model's does: the furniture is too big for two arms "
            "facing each other (check the units, --units)"
        )
    ways = "; ".join(
        f"two {model_label(o.model)} at (±{o.best[0].distance_m:.2f}, 0, "
        f"{o.best[0].height_m:.2f}) m"
        for o in others
    )
    return f"{head}; these would: {ways} (`furniplan cell suggest ... --arm MODEL`)"


def _write_cell(path: Path, model: str, best: BaseScore) -> None:
    import yaml

    from furniplan.cell.suggest import suggested_cell_dict
    from furniplan.output.files import write_atomic

    data = suggested_cell_dict(model, best)
    if path.suffix.lower() == ".json":
        text = json.dumps(data, indent=2) + "\n"
    else:
        text = yaml.safe_dump(data, sort_keys=False)
    write_atomic(path, text)
