"""The planning options ``plan``, ``demo`` and ``batch`` share: their parser
arguments, and the ``PlanConfig`` they make."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from furniplan import option_types as opt
from furniplan.config import PlanConfig
from furniplan.errors import ConfigError

OPTION_NAMES = ("strategy", "contact_rule", "orientation", "tool", "cup")
"""The options a batch record keeps, so a resumed batch replans what changed."""


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """The options of a planning run (the same defaults everywhere)."""
    p.add_argument("--strategy", default="default", choices=["default", "paper"])
    p.add_argument("--contact-rule", default="connected", choices=["connected", "paper"])
    p.add_argument(
        "--orientation", default="auto", choices=["auto", "as-is"],
        help="auto (default): rest the assembly on the face that plans; as-is: as modelled",
    )  # fmt: skip
    p.add_argument(
        "--tool", default="suction", metavar="TOOL",
        help="the tool of both arms: suction, 2f85 or 2f140 (Robotiq parallel jaws); "
        "or one per arm, e.g. A=suction,B=2f85 (default suction)",
    )  # fmt: skip
    p.add_argument(
        "--cup", type=opt.cup_mm, default=30.0, metavar="MM",
        help="suction cup diameter in mm (default 30); smaller cups fit narrower faces",
    )  # fmt: skip


def options_of(args: argparse.Namespace) -> dict[str, Any]:
    """The shared options of parsed ``args``, by ``OPTION_NAMES``."""
    return {name: getattr(args, name) for name in OPTION_NAMES}


def plan_config(
    options: Mapping[str, Any], *, seed: int = 0, timeout_s: float = 300.0
) -> PlanConfig:
    """The ``PlanConfig`` of ``options`` (``options_of``); ``ConfigError`` says what is wrong."""
    from furniplan.robot.tool import parse_tools

    cup = float(options.get("cup", 30.0))
    if not 5.0 <= cup <= 200.0:
        raise ConfigError(
            f"--cup {cup:g}: the suction cup diameter is in millimetres, from 5 to 200 "
            "(e.g. --cup 20)"
        )
    tools = parse_tools(str(options.get("tool", "suction")))
    return PlanConfig(
        strategy=str(options.get("strategy", "default")),
        contact_rule=str(options.get("contact_rule", "connected")),
        orientation=str(options.get("orientation", "auto")),
        seed=seed,
        timeout_s=timeout_s,
        cup_diameter_m=cup * 1e-3,
        tools=tuple(sorted(tools.items())),
    )
