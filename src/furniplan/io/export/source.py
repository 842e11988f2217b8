"""What an export reads from a plan file: the plan, its name, and each arm's tool.

The tool kind comes from ``workcell.tool.kind`` (or a per-arm
``workcell.tools.<arm>.kind``) where the plan records one; older plans carry
only the vacuum tool's size and mean suction.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from furniplan.errors import BlueprintError
from furniplan.io.plan_json import read_plan
from furniplan.plan import PLAN_FORMAT_VERSION, Plan

SUCTION = "suction"


@dataclass(frozen=True)
class ToolSpec:
    """One arm's tool as the plan records it.

    kind: "suction", or a parallel gripper's model (e.g. "robotiq_2f85").
    length_m: flange to TCP along the flange z axis.
    cup_diameter_m: the suction cup's diameter (None for a gripper).
    """

    kind: str
    length_m: float
    cup_diameter_m: float | None = None

    @property
    def is_suction(self) -> bool:
        return self.kind in (SUCTION, "vacuum")


@dataclass(frozen=True, eq=False)
class PlanSource:
    """A plan to export. path: where it was read from (None for a plan in memory);
    tools: arm → its tool; raw: the file's JSON object ({} for a plan in memory)."""

    plan: Plan
    name: str
    path: Path | None
    tools: dict[str, ToolSpec]
    raw: dict[str, Any]

    def tool_set(self, arm: str) -> dict[str, ToolSpec]:
        """Every tool ``arm`` carries in a plan with tool changes, spec → tool (the first
        its tool at the start); empty when it keeps one tool."""
        records = self.plan.arm_tools.get(arm, {})
        if len(records) < 2:
            return {}
        return {spec: _tool(dict(rec), self.plan) for spec, rec in records.items()}

    def changer_lock_out(self, arm: str) -> int:
        """The standard output locking ``arm``'s tool changer (the cell record's
        ``lock_out``; 2 when it gives none)."""
        arms = (self.plan.cell or {}).get("arms", {})
        return int((arms.get(arm, {}).get("tool_changer") or {}).get("lock_out", 2))


def _version(text: object) -> tuple[int, ...] | None:
    try:
        return tuple(int(x) for x in str(text).split("."))
    except ValueError:
        return None


def _tool(record: dict[str, Any], plan: Plan) -> ToolSpec:
    kind = str(record.get("kind", SUCTION)).lower()
    length = float(record.get("length_m", plan.tool_length_m))
    cup = record.get("cup_diameter_m", plan.cup_diameter_m if kind == SUCTION else None)
    return ToolSpec(kind, length, None if cup is None else float(cup))


def tools_of(plan: Plan, workcell: dict[str, Any]) -> dict[str, ToolSpec]:
    """arm → tool, from a plan file's ``workcell`` record (suction when unrecorded)."""
    shared = workcell.get("tool") or {}
    per_arm = workcell.get("tools") or {}
    return {arm: _tool(per_arm.get(arm) or shared, plan) for arm in sorted(plan.T_world_base)}


def read_source(path: Path) -> PlanSource:
    """Read a plan file to export; a file no export can use raises BlueprintError."""
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except FileNotFoundError:
        raise BlueprintError(f"{path}: no such plan file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BlueprintError(f"{path}: not a readable JSON plan ({e})") from None
    if isinstance(raw, dict) and raw.get("format") == "furniplan-plan":
        have, mine = _version(raw.get("format_version")), _version(PLAN_FORMAT_VERSION)
        if have is not None and mine is not None and have[:1] > mine[:1]:
            raise BlueprintError(
                f"{path}: format_version {raw['format_version']!r} was written by a newer "
                f"furniplan; this one reads {PLAN_FORMAT_VERSION!r}: upgrade furniplan to "
                "export it"
            )
    plan = read_plan(path)
    return source_of(plan, path, raw)


def source_of(
    plan: Plan, path: Path | None = None, raw: dict[str, Any] | None = None
) -> PlanSource:
    """Wrap a plan for export, refusing one that has nothing to run."""
    where = str(path) if path is not None else f"plan {plan.assembly!r}"
    if plan.status != "planned":
        why = plan.reason.splitlines()[0] if plan.reason else "no reason given"
        raise BlueprintError(
            f"{where}: status {plan.status!r} ({why}); "
            "there is no arm program to export: plan the assembly first"
        )
    if not plan.steps:
        raise BlueprintError(
            f"{where}: the plan has no arm steps (planned with --no-arms?); "
            "re-run `furniplan plan` without --no-arms to export it"
        )
    raw = raw or {}
    return PlanSource(plan, plan.assembly, path, tools_of(plan, raw.get("workcell") or {}), raw)
