"""Tools by name: the specs ``--tool`` and plan files give (``suction:20``,
``2f85``, one per arm as ``A=suction:20,B=2f85``), and each tool's own mass."""

from __future__ import annotations

from dataclasses import replace

from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.errors import ConfigError
from furniplan.robot.tool import (
    ROBOTIQ_2F85,
    ROBOTIQ_2F140,
    ParallelJawTool,
    Tool,
    VacuumTool,
)

TOOL_NAMES = ("suction", "2f85", "2f140")
AUTO = "auto"
"""``--tool auto``: the planner picks each arm's tool from the tools on offer."""

_SPEC_HELP = (
    "suction, suction:MM (a cup MM millimetres across, 5 to 200), 2f85 or 2f140; "
    "one for both arms, or one per arm as A=suction:20,B=2f85, or auto"
)


def make_tool(spec: str, cup_diameter_m: float = CUP_DIAMETER_M) -> VacuumTool | ParallelJawTool:
    """The tool of ``spec``: a name of ``TOOL_NAMES``, or "suction:MM" for a cup MM
    millimetres across (plain "suction": a cup of ``cup_diameter_m``)."""
    name, _, size = spec.strip().lower().replace("-", "").partition(":")
    if name == "suction":
        if size:
            try:
                mm = float(size)
            except ValueError:
                mm = float("nan")
            if not 5.0 <= mm <= 200.0:
                raise ConfigError(
                    f"tool {spec!r}: the cup's size is in millimetres, from 5 to 200 "
                    "(e.g. suction:20)"
                )
            cup_diameter_m = mm * 1e-3
        return VacuumTool(cup_diameter_m=cup_diameter_m)
    if size:
        raise ConfigError(f"tool {spec!r}: only the suction cup takes a size; the tools are "
                          f"{_SPEC_HELP}")  # fmt: skip
    if name == "2f85":
        return ROBOTIQ_2F85
    if name == "2f140":
        return ROBOTIQ_2F140
    raise ConfigError(f"unknown tool {spec!r}; the tools are {_SPEC_HELP}")


def parse_tools(text: str, arms: tuple[str, ...] = ("A", "B")) -> dict[str, str] | None:
    """Arm → tool spec from ``--tool``: one spec for every arm ("2f85", "suction:20"),
    one per arm ("A=suction:20,B=2f85"; arms not named keep the suction cup), or None
    for "auto" (the planner picks). An arm named twice is refused: one of its two
    tools would win silently."""
    text = text.strip()
    if text.lower() == AUTO:
        return None
    if "=" not in text:
        make_tool(text)
        return {a: _spec_text(text) for a in arms}
    out = {a: "suction" for a in arms}
    named: set[str] = set()
    for item in text.split(","):
        arm, sep, name = item.partition("=")
        arm = arm.strip().upper()
        if not sep or arm not in arms:
            raise ConfigError(
                f"--tool {text!r}: expected ARM=TOOL items with ARM one of "
                f"{', '.join(arms)}, e.g. A=suction:20,B=2f85"
            )
        make_tool(name)
        if arm in named:
            raise ConfigError(
                f"--tool {text!r}: arm {arm} is named twice; give each arm one tool, "
                "e.g. A=suction,B=2f85"
            )
        named.add(arm)
        out[arm] = _spec_text(name)
    return out


def _spec_text(spec: str) -> str:
    return spec.strip().lower().replace("-", "")


def tool_from_dict(d: dict[str, object]) -> VacuumTool | ParallelJawTool:
    """The tool a plan file records (``to_dict``)."""
    if d.get("kind", "suction") == "suction":
        return VacuumTool(
            length_m=float(d.get("length_m", TOOL_LENGTH_M)),  # type: ignore[arg-type]
            cup_diameter_m=float(d.get("cup_diameter_m", CUP_DIAMETER_M)),  # type: ignore[arg-type]
        )
    base = make_tool(str(d.get("name", "2f85")))
    assert isinstance(base, ParallelJawTool)
    keys = {f for f in base.__dataclass_fields__ if f in d and f not in ("name", "palm_m")}
    changes: dict[str, object] = {k: float(d[k]) for k in keys}  # type: ignore[arg-type]
    if "palm_m" in d:
        palm = list(d["palm_m"])  # type: ignore[call-overload]
        changes["palm_m"] = (float(palm[0]), float(palm[1]))
    return replace(base, **changes)  # type: ignore[arg-type]


TOOL_MASS_KG: dict[str, float] = {"suction": 0.3, "2f85": 0.925, "2f140": 1.025}
"""Each tool's own mass, kg, part of what the arm carries: the Robotiq 2F-85 and 2F-140
(data sheets, with their coupling); a suction cup with its fitting and vacuum
generator, about 0.3 kg."""


def tool_mass_kg(tool: Tool) -> float:
    """The mass of ``tool`` (``TOOL_MASS_KG`` by its name)."""
    return TOOL_MASS_KG.get(tool.name, 0.0)
