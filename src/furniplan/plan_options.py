"""The planning options ``plan``, ``demo`` and ``batch`` share, as values: their names,
their defaults, and the ``PlanConfig`` they make (the parser's side is ``cli/plan_args.py``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, cast

from furniplan.config import ContactRule, Orientation, PlanConfig, Strategy
from furniplan.errors import ConfigError

OPTION_NAMES = ("strategy", "contact_rule", "orientation", "tool", "cup", "density", "vacuum")
"""The options a batch record keeps, so a resumed batch replans what changed."""

OPTION_DEFAULTS: Mapping[str, Any] = {
    "strategy": "default",
    "contact_rule": "connected",
    "orientation": "auto",
    "tool": "auto",
    "cup": 30.0,
    "density": 700.0,
    "vacuum": None,
}
"""Each of ``OPTION_NAMES`` → its default (the command line's, millimetres for ``cup``,
kg/m³ for ``density``, kPa for ``vacuum``)."""
DENSITY_KG_M3 = (50.0, 3000.0)
"""The densities ``--density`` accepts, kg/m³: from foam core to aluminium."""
VACUUM_KPA = (5.0, 95.0)
"""The vacuums ``--vacuum`` accepts, kPa below ambient: short of a perfect one."""


def plan_config(
    options: Mapping[str, Any], *, seed: int = 0, timeout_s: float = 300.0
) -> PlanConfig:
    """The ``PlanConfig`` of ``options`` (``OPTION_NAMES``); ``ConfigError`` says what is wrong."""
    from furniplan.robot.tool_specs import parse_tools

    cup = float(options.get("cup", OPTION_DEFAULTS["cup"]))
    if not 5.0 <= cup <= 200.0:
        raise ConfigError(
            f"--cup {cup:g}: the suction cup diameter is in millimetres, from 5 to 200 "
            "(e.g. --cup 20)"
        )
    density = float(options.get("density", OPTION_DEFAULTS["density"]))
    if not DENSITY_KG_M3[0] <= density <= DENSITY_KG_M3[1]:
        raise ConfigError(
            f"--density {density:g}: the parts' density is in kg/m³, from "
            f"{DENSITY_KG_M3[0]:g} to {DENSITY_KG_M3[1]:g} "
            "(e.g. --density 350)"
        )
    vacuum = options.get("vacuum")
    if vacuum is not None and not VACUUM_KPA[0] <= float(vacuum) <= VACUUM_KPA[1]:
        raise ConfigError(
            f"--vacuum {float(vacuum):g}: the cups' vacuum is in kPa below ambient, from "
            f"{VACUUM_KPA[0]:g} to {VACUUM_KPA[1]:g} (e.g. --vacuum 60)"
        )
    tools = parse_tools(str(options.get("tool", OPTION_DEFAULTS["tool"])))
    return PlanConfig(
        # Checked where they are used, by the sequence planner (ConfigError names them).
        strategy=cast(Strategy, str(options.get("strategy", OPTION_DEFAULTS["strategy"]))),
        contact_rule=cast(
            ContactRule, str(options.get("contact_rule", OPTION_DEFAULTS["contact_rule"]))
        ),
        orientation=cast(
            Orientation, str(options.get("orientation", OPTION_DEFAULTS["orientation"]))
        ),
        seed=seed,
        timeout_s=timeout_s,
        cup_diameter_m=cup * 1e-3,
        density_kg_m3=density,
        vacuum_kpa=None if vacuum is None else float(vacuum),
        tools=None if tools is None else tuple(sorted(tools.items())),
    )
