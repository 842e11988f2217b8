"""What ``furniplan inspect`` says of the cell's reach (``cell/work_reach.py``): per
part, the arms that reach it at its final pose; per arm, its work area against its
reach."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.robot.reach_models import model_label


def print_reach(console: Console, reach: dict[str, Any]) -> None:
    """The reach report ``reach_dict`` made, as the terminal's table and lines."""
    arms = [a["arm"] for a in reach["arms"]]
    console.print(
        f"reach in cell {escape(reach['cell'])!r} (the parts as modelled; an arm reaches a "
        "part when its IK puts the TCP on the centre of one of the part's largest flat "
        "faces, pointing into it)"
    )
    table = Table("part", *(f"arm {a}" for a in arms), "reached by")
    for p in reach["parts"]:
        cells = [_arm_cell(p, a) for a in arms]
        table.add_row(p["name"], *cells, _by(p["arms"], arms))
    console.print(table)
    for a in reach["arms"]:
        console.print(escape(_area_line(a)))


def _arm_cell(part: dict[str, Any], arm: str) -> str:
    if arm in part["arms"]:
        return "yes"
    beyond = part["beyond_reach_m"][arm]
    if beyond > 0.0:
        return f"no: {beyond:.2f} m short"
    if part["face_poses"] == 0:
        return "no: no flat face turned up"
    return "no: in reach, not at a face's pose"


def _by(reached: list[str], arms: list[str]) -> str:
    if not reached:
        return "neither"
    return "both" if len(reached) == len(arms) == 2 else ", ".join(reached)


def _area_line(a: dict[str, Any]) -> str:
    reach = a["reach_m"]
    far = a["assembly_farthest_m"]
    line = (
        f"arm {a['arm']} ({model_label(a['model'])}, {a['tool']}): TCP reach {reach:.2f} m from "
        f"the shoulder; the assembly's farthest point {far:.2f} m ({_within(far, reach)})"
    )
    if not a["staging_regions"]:
        radius = a["surface_radius_m"]
        if radius <= 0.0:
            return f"{line}; staging: the surface is out of its reach"
        return f"{line}; staging: the surface within {radius:.2f} m of the base's axis"
    spans = []
    for k, r in enumerate(a["staging_regions"]):
        near, far = r["nearest_m"], r["farthest_m"]
        how = "in reach" if far <= reach else ("partly" if near <= reach else "out of reach")
        spans.append(f"region {k} {near:.2f}-{far:.2f} m ({how})")
    return f"{line}; staging: " + ", ".join(spans)


def _within(distance: float, reach: float) -> str:
    if distance <= reach:
        return "within it"
    return f"{distance - reach:.2f} m beyond it"
