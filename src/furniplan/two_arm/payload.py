"""What an arm may carry: a part and its tool together within the arm's payload.

A part's mass is its volume at ``PlanConfig.density_kg_m3``. A part no arm can carry
with any tool it may use is refused before any search, naming the part, its mass and
the payloads; an arm that cannot carry a part with its tool never places it
(``grasp_choice``), so the other arm does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.robot.tool import Tool
from furniplan.robot.workcell import Workcell


def part_mass_kg(part: Part, config: PlanConfig) -> float:
    """The part's mass at the board's density."""
    return part.volume_m3 * config.density_kg_m3


def over_payload(workcell: Workcell, arm: str, tool: Tool, mass_kg: float) -> str:
    """Why ``arm`` cannot carry a part of ``mass_kg`` with ``tool``, or ""."""
    tool_kg, payload = workcell.tool_mass(tool), workcell.payload_of(arm)
    if mass_kg + tool_kg <= payload + 1e-9:
        return ""
    return (
        f"{mass_kg:.2f} kg with the {tool.label} ({tool_kg:.2f} kg) is over arm {arm}'s "
        f"payload of {payload:.2f} kg ({workcell.model_of(arm).name.upper()})"
    )


def check_payload(
    assembly: Assembly,
    workcell: Workcell,
    tools: Mapping[str, Sequence[Tool]],
    config: PlanConfig,
) -> None:
    """Raise ``NoPlanPossible`` for the first part that no arm carries with any of its
    ``tools`` (arm → the tools it may use)."""
    for part in assembly.parts:
        mass = part_mass_kg(part, config)
        whys = [over_payload(workcell, a, t, mass) for a in workcell.arm_names for t in tools[a]]
        if all(whys):
            lightest = min((t for a in workcell.arm_names for t in tools[a]),
                           key=workcell.tool_mass)  # fmt: skip
            payloads = ", ".join(
                f"arm {a} {workcell.payload_of(a):.2f} kg ({workcell.model_of(a).name.upper()})"
                for a in workcell.arm_names
            )
            raise NoPlanPossible(
                f"part {part.name!r} weighs {mass:.2f} kg (at {config.density_kg_m3:.0f} "
                f"kg/m³): with its lightest tool, the {lightest.label} "
                f"({workcell.tool_mass(lightest):.2f} kg), it is over every arm's payload "
                f"({payloads})",
                part=part.name,
            )
