"""The planning arguments ``plan``, ``demo`` and ``batch`` share (defaults:
``plan_options.OPTION_DEFAULTS``)."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any

from furniplan.cli import option_types as opt
from furniplan.plan_options import OPTION_DEFAULTS, OPTION_NAMES

if TYPE_CHECKING:
    from furniplan.robot.workcell import Workcell


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """The options of a planning run (the same defaults everywhere)."""
    d = OPTION_DEFAULTS
    p.add_argument("--strategy", default=d["strategy"], choices=["default", "paper"])
    p.add_argument("--contact-rule", default=d["contact_rule"], choices=["connected", "paper"])
    p.add_argument(
        "--orientation", default=d["orientation"], choices=["auto", "as-is"],
        help="auto (default): rest the assembly on the face that plans; as-is: as modelled",
    )  # fmt: skip
    p.add_argument(
        "--tool", type=opt.tools, default=d["tool"], metavar="TOOL",
        help="auto (default): each arm's tool picked from the offer (the cup at --cup "
        "and at 20 mm, the 2F-85); or the tool of both arms: suction, suction:MM, 2f85 "
        "or 2f140 (Robotiq parallel jaws); or one per arm, e.g. A=suction,B=2f85",
    )  # fmt: skip
    p.add_argument(
        "--cup", type=opt.cup_mm, default=d["cup"], metavar="MM",
        help="suction cup diameter in mm (default 30); smaller cups fit narrower faces",
    )  # fmt: skip
    p.add_argument(
        "--density", type=opt.density, default=d["density"], metavar="KG_M3",
        help="the parts' density, for their masses (default 700, particle board; "
        "hollow-core board is about 350)",
    )  # fmt: skip
    p.add_argument(
        "--vacuum", type=opt.vacuum, default=d["vacuum"], metavar="KPA",
        help="the suction cups' vacuum, kPa below ambient (60 is what cups are rated at): "
        "a cup then carries a part only where its pull holds the load; default: no limit",
    )  # fmt: skip
    p.add_argument(
        "--cell", type=opt.cell_file, default=None, metavar="FILE",
        help="the robot cell (YAML or JSON, docs/robot-cell.md): arms, bases, surface, "
        "staging regions, tools, obstacles; default: the paper's two UR5s",
    )  # fmt: skip


def add_scale_option(p: argparse.ArgumentParser) -> None:
    """``--scale``: plan the furniture larger (or smaller) than its files draw it."""
    p.add_argument(
        "--scale", type=opt.scale, default=1.0, metavar="S",
        help="enlarge the model S times, e.g. 2 for a model drawn at half its real size "
        "(default 1)",
    )  # fmt: skip


def cell_of(args: argparse.Namespace) -> Workcell | None:
    """The cell ``--cell`` names, read and checked (None without one). Raises
    ``CellFileError`` (a ``ConfigError``) naming the file and the field."""
    path = getattr(args, "cell", None)
    if path is None:
        return None
    from furniplan.cell import load_cell

    return load_cell(path)


def cell_option(args: argparse.Namespace) -> dict[str, Any]:
    """``{"cell": its JSON}`` for a batch's options when ``--cell`` names one, else {}:
    a batch record keeps the whole cell, so a resumed batch replans when it changed."""
    cell = cell_of(args)
    if cell is None:
        return {}
    from furniplan.cell import cell_to_dict

    return {"cell": json.dumps(cell_to_dict(cell), sort_keys=True, separators=(",", ":"))}


def options_of(args: argparse.Namespace) -> dict[str, Any]:
    """The shared options of parsed ``args``, by ``OPTION_NAMES``."""
    return {name: getattr(args, name) for name in OPTION_NAMES}
