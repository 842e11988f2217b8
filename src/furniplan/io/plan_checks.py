"""Checks a plan.json must pass before anything reads it: it may come from anywhere.

``check_bounds`` runs before the JSON Schema (so a crafted file cannot make the
schema check slow or deep): nesting depth, list lengths and that every number
is finite. ``check_meaning`` runs after it: arms named in the workcell, parts
of the plan, poses that are rigid transforms, times that move forward, a scale
that is its unit's. Each
raises ``BlueprintError`` naming the JSON path (``/steps/0/segments/2/q_rad``).
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from furniplan.blueprint.units import UNIT_SCALES_M
from furniplan.errors import BlueprintError

MAX_PLAN_BYTES = 256 * 2**20
"""A plan file larger than this is refused before it is parsed."""
MAX_DEPTH = 16
"""The deepest real nesting is 7 (a removal pose's number); more is a crafted file."""
MAX_LIST = 100_000
"""The longest list furniplan writes is a segment's rows (hundreds); more is refused."""
ARM_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,15}")
"""Arm names become MuJoCo body names, so they are plain identifiers."""
_ROTATION_TOL = 1e-6


def _fail(path: list[Any] | tuple[Any, ...], what: str) -> BlueprintError:
    return BlueprintError(f"plan JSON at /{'/'.join(str(p) for p in path)}: {what}")


def check_bounds(data: Any) -> None:
    """Depth at most ``MAX_DEPTH``, lists at most ``MAX_LIST`` long, every number finite.

    Iterative, so a nesting bomb cannot exhaust the stack.
    """
    todo: list[tuple[Any, tuple[Any, ...]]] = [(data, ())]
    while todo:
        value, path = todo.pop()
        if isinstance(value, bool) or value is None or isinstance(value, str):
            continue
        if isinstance(value, float):
            if not math.isfinite(value):
                raise _fail(path, f"{value} is not a finite number; remake the plan")
            continue
        if isinstance(value, int):
            continue
        if len(path) >= MAX_DEPTH:
            raise _fail(path, f"nested deeper than {MAX_DEPTH} levels; not a furniplan plan")
        if isinstance(value, list):
            if len(value) > MAX_LIST:
                raise _fail(path, f"{len(value)} entries, more than the {MAX_LIST} a plan may hold")
            # A row of finite floats (joints, times: most of a plan) holds nothing to
            # refuse; any other list is walked, so its first fault is found as before.
            if all(type(v) is float for v in value) and all(map(math.isfinite, value)):
                continue
            todo.extend((v, (*path, i)) for i, v in enumerate(value))
        elif isinstance(value, dict):
            todo.extend((v, (*path, k)) for k, v in value.items())


def _check_pose(T: Any, path: tuple[Any, ...]) -> None:
    M = np.asarray(T, dtype=float)
    if not np.allclose(M[3], [0.0, 0.0, 0.0, 1.0], atol=_ROTATION_TOL):
        raise _fail(path, "a pose's last row must be 0 0 0 1")
    R = M[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=_ROTATION_TOL) or np.linalg.det(R) < 0:
        raise _fail(path, "a pose's upper 3x3 block must be a rotation")


_NESTED = (dict, list)


def _poses(value: Any, path: tuple[Any, ...]) -> None:
    """Every ``T_*`` value (a pose, a list of them, or a map of them) under ``value``."""
    todo = [(value, path)]
    while todo:
        v, p = todo.pop()
        if isinstance(v, dict):
            for k, sub in v.items():
                if k == "T_world_cad":  # scales file units to metres: not rigid
                    continue
                if k.startswith("T_") or k == "removal_poses":
                    if isinstance(sub, dict):
                        for name, T in sub.items():
                            _check_pose(T, (*p, k, name))
                    elif k == "removal_poses":
                        for i, T in enumerate(sub):
                            _check_pose(T, (*p, k, i))
                    elif sub is not None:
                        _check_pose(sub, (*p, k))
                else:
                    todo.append((sub, (*p, k)))
        elif isinstance(v, list):  # a pose lies in a map: numbers are passed over
            todo.extend((sub, (*p, i)) for i, sub in enumerate(v) if isinstance(sub, _NESTED))


def check_meaning(data: dict[str, Any]) -> None:
    """What the schema cannot say: names that refer to something, rigid poses, forward time.

    ``data`` has passed the schema.
    """
    arms = set(data["workcell"]["T_world_base"])
    for arm in sorted(arms):
        if not ARM_NAME.fullmatch(arm):
            raise _fail(
                ("workcell", "T_world_base", arm),
                "an arm name is a letter then up to 15 letters, digits or _",
            )
    seq = data["disassembly"]
    parts = set(seq["removal_order"]) if seq is not None else {s["part"] for s in data["steps"]}
    if seq is not None and sorted(seq["assembly_order"]) != sorted(parts):
        raise _fail(("disassembly", "assembly_order"), "not the parts of removal_order")
    _poses(data, ())

    def known_arm(arm: Any, path: tuple[Any, ...], may_be_none: bool = False) -> None:
        if (arm is None and may_be_none) or arm in arms:
            return
        known = ", ".join(sorted(arms)) or "none: the plan has no arms"
        raise _fail(path, f"unknown arm {arm!r}; the workcell's arms are {known}")

    def known_part(part: Any, path: tuple[Any, ...], may_be_none: bool = False) -> None:
        if (part is None and may_be_none) or part in parts:
            return
        raise _fail(path, f"unknown part {part!r}; not a part of the plan")

    for i, step in enumerate(data["steps"]):
        where: tuple[Any, ...] = ("steps", i)
        known_arm(step["arm"], (*where, "arm"))
        known_arm(step["hold_arm"], (*where, "hold_arm"), may_be_none=True)
        known_part(step["part"], (*where, "part"))
        if not 0.0 <= step["start_s"] <= step["end_s"]:
            raise _fail(where, "start_s must be >= 0 and not after end_s")
        for j, seg in enumerate(step["segments"]):
            known_arm(seg["arm"], (*where, "segments", j, "arm"))
            known_part(seg["part"], (*where, "segments", j, "part"), may_be_none=True)
    carried = data["workcell"].get("arm_tools", {})

    def known_tool(arm: str, spec: Any, path: tuple[Any, ...]) -> None:
        if spec in carried.get(arm, {}):
            return
        listed = ", ".join(carried.get(arm, {})) or "none: workcell.arm_tools lists none"
        raise _fail(path, f"unknown tool {spec!r} of arm {arm!r}; its tools are {listed}")

    for arm in carried:
        known_arm(arm, ("workcell", "arm_tools", arm))
    for i, step in enumerate(data["steps"]):
        for arm, spec in step.get("tools", {}).items():
            known_arm(arm, ("steps", i, "tools", arm))
            known_tool(arm, spec, ("steps", i, "tools", arm))
    for i, event in enumerate(data["events"]):
        known_arm(event["arm"], ("events", i, "arm"))
        known_part(event["part"], ("events", i, "part"))
        if event["kind"] == "tool_change":
            known_tool(event["arm"], event["tool"], ("events", i, "tool"))
            known_tool(event["arm"], event["from_tool"], ("events", i, "from_tool"))
    _scale(data.get("scale"))


def _scale(scale: dict[str, Any] | None) -> None:
    """A recorded scale's metres per unit are those of its unit."""
    if scale is None:
        return
    units, factor = scale["units_in_file"], scale["m_per_unit"]
    if not math.isclose(factor, UNIT_SCALES_M[units], rel_tol=1e-12):
        raise _fail(
            ("scale", "m_per_unit"),
            f"{factor:g} m per unit, but a unit of {units!r} is {UNIT_SCALES_M[units]:g} m; "
            "re-run `furniplan plan` to remake the file",
        )
