"""The cell as a plan records it (``workcell.cell`` of plan.json): a cell file's
object with every default filled in, so that reading it back
(``furniplan.cell.cell_from_dict``) gives the same cell."""

from __future__ import annotations

import math
from typing import Any

from furniplan.robot.arm import ArmModel
from furniplan.robot.workcell import MeshObstacle, ToolChanger, Workcell

CELL_FORMAT_VERSION = "1.2"
"""The version of the cell file format (``furniplan/data/cell.schema.json``): 1.1 adds
each arm's speed limits (``limits``) and tool changer (``tool_changer``), 1.2 obstacles
given as meshes. A record says the oldest version that holds what it uses, so that a
cell without them is recorded as before."""
_BEFORE_LIMITS = "1.0"
_BEFORE_MESHES = "1.1"


def cell_to_dict(cell: Workcell) -> dict[str, Any]:
    """The cell file object of ``cell``, every default filled in."""
    outline = cell.surface.outline
    arms: dict[str, Any] = {}
    for a in cell.arm_names:
        T = cell.mount(a).T_world_base
        model = cell.model_of(a)
        rec: dict[str, Any] = {
            "model": model.name,
            "base": [float(v) for v in T[:3, 3]],
            "yaw_deg": _deg(math.atan2(float(T[1, 0]), float(T[0, 0]))),
            "pedestal_m": pedestal_height_m(cell, a),
            "payload_kg": cell.payload_of(a),
            "joint_limits_deg": [
                [math.degrees(lo), math.degrees(hi)]
                for lo, hi in zip(model.lower_rad.tolist(), model.upper_rad.tolist(), strict=True)
            ],
        }
        if not model.has_maker_speeds:
            rec["limits"] = _speed_limits(model)
        offer = cell.own_offer_of(a)
        if offer is not None:
            rec["tools"] = [_tool_item(cell, spec) for spec in offer]
        changer = cell.changer_of(a)
        if changer is not None:
            rec["tool_changer"] = _changer(cell, changer)
        arms[a] = rec
    surface: dict[str, Any] = {"kind": "floor"}
    if outline is not None:
        x0, y0, x1, y1 = outline
        surface = {
            "kind": "table",
            "height_m": cell.surface.table_height_m,
            "outline_m": [[x0, y0], [x1, y1]],
        }
    return {
        "format": "furniplan-cell",
        "format_version": _version(arms, bool(cell.meshes)),
        "name": cell.name,
        "arms": arms,
        "surface": surface,
        "staging": [[[x0, y0], [x1, y1]] for x0, y0, x1, y1 in cell.staging],
        "obstacles": [
            {
                "name": o.name,
                "centre_m": [float(v) for v in o.T_world_box[:3, 3]],
                "size_m": [float(2.0 * h) for h in o.half_extents_m],
                "yaw_deg": _deg(math.atan2(o.T_world_box[1, 0], o.T_world_box[0, 0])),
            }
            for o in cell.obstacles
        ]
        + [_mesh(m) for m in cell.meshes],
    }


def _version(arms: dict[str, Any], meshes: bool) -> str:
    """The oldest cell format that says what ``arms`` and the obstacles hold."""
    if meshes:
        return CELL_FORMAT_VERSION
    new = any("limits" in rec or "tool_changer" in rec for rec in arms.values())
    return _BEFORE_MESHES if new else _BEFORE_LIMITS


def _mesh(m: MeshObstacle) -> dict[str, Any]:
    """A mesh obstacle's record: the mesh itself (metres, its own frame), so a plan
    replays and checks in its cell without the cell's files."""
    T = m.T_world_mesh
    return {
        "name": m.name,
        "mesh": {"vertices_m": m.vertices_m.tolist(), "faces": m.faces.tolist()},
        "centre_m": [float(v) for v in T[:3, 3]],
        "yaw_deg": _deg(math.atan2(float(T[1, 0]), float(T[0, 0]))),
    }


def _speed_limits(model: ArmModel) -> dict[str, Any]:
    """An arm's ``limits`` record, written only where the cell sets them (so a plan in
    a cell with the maker's limits reads as it did before speed limits were recorded)."""
    out: dict[str, Any] = {
        "joint_speed_deg_s": [math.degrees(v) for v in model.max_speed_rad_s.tolist()],
        "joint_accel_deg_s2": [math.degrees(v) for v in model.max_accel_rad_s2.tolist()],
    }
    if model.max_tool_speed_m_s is not None:
        out["tool_speed_m_s"] = model.max_tool_speed_m_s
    return out


def _changer(cell: Workcell, changer: ToolChanger) -> dict[str, Any]:
    T = changer.T_world_dock
    return {
        "stand_m": [float(v) for v in T[:3, 3]],
        "yaw_deg": _deg(math.atan2(float(T[1, 0]), float(T[0, 0]))),
        "tools": [_tool_item(cell, spec) for spec in changer.tools],
        "change_s": changer.change_s,
        "lock_out": changer.lock_out,
    }


def _tool_item(cell: Workcell, spec: str) -> str | dict[str, Any]:
    masses = dict(cell.tool_masses)
    return spec if spec not in masses else {"tool": spec, "mass_kg": masses[spec]}


def pedestal_height_m(cell: Workcell, arm: str) -> float:
    """How tall arm ``arm``'s pedestal is: from what it stands on up to its base."""
    return float(cell.mount(arm).T_world_base[2, 3]) - _below(cell, arm)


def _below(cell: Workcell, arm: str) -> float:
    """The height of what arm ``arm`` stands on: the table's top (0) or the floor."""
    outline = cell.surface.outline
    if outline is None:
        return 0.0
    x, y = cell.mount(arm).T_world_base[:2, 3]
    x0, y0, x1, y1 = outline
    return 0.0 if x0 <= x <= x1 and y0 <= y <= y1 else -cell.surface.table_height_m


def _deg(rad: float) -> float:
    """Degrees to a nanodegree (a base facing the centre along -x is 0, not -1e-14)."""
    return round(math.degrees(rad), 9) + 0.0
