"""A current plan dict as the writers of older format versions wrote it.

Each version's writer left out what it did not know yet (see docs/plan-format.md,
Versions): 3.2's tool changes, 3.1's scale factor, density and vacuum, 3.0's
``scale`` and tool event names (``suction_on``/``suction_off`` before), 2.3's cell
records and absolute paths, 2.2's holder records, tool choice and staged tip angle, 2.1's body part
frame (2.0 and 1.0 wrote part-frame values with the world's axes at the final
pose), 2.0's id, tools and jaw widths.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from furniplan.io import plan_id_of

OLD_EVENT_NAMES = {"grip": "suction_on", "ungrip": "suction_off"}
OLD_PART_FRAME = "origin at the part's volume centroid, axes those of the world at the final pose"


def _version(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in text.split("."))


def as_written_by(version: str, current: dict[str, Any]) -> dict[str, Any]:
    """The plan dict ``current`` (format 3.2, a plan without tool changes) as furniplan
    ``version`` wrote it."""
    d = copy.deepcopy(current)
    v = _version(version)
    d["format_version"] = version
    if v < (3, 2):
        assert "arm_tools" not in d["workcell"], "a plan with tool changes has no older form"
    if v < (3, 1):
        del d["density_kg_m3"], d["vacuum_kpa"]
        if d["scale"] is not None:
            del d["scale"]["factor"]
    if v < (3, 0):
        del d["scale"]
        for e in d["events"]:
            e["kind"] = OLD_EVENT_NAMES.get(e["kind"], e["kind"])
    if v < (2, 3):
        d["workcell"].pop("cell", None)
        d["workcell"].pop("arm_models", None)
        for record in [d, *(d.get("parts") or [])]:
            record.pop("source_abs", None)
    if v < (2, 2):
        d.pop("tool_choice", None)
        for st in d["steps"]:
            for key in ("held_part", "unheld", "fasten", "staged_tip_deg"):
                st.pop(key, None)
    if v < (2, 1):
        _to_world_axes_part_frame(d)
    if v < (2, 0):
        del d["workcell"]["tools"]
        for grasp in [st["grasp"] for st in d["steps"]] + [
            p["grasp"] for p in d.get("parts") or [] if p["grasp"] is not None
        ]:
            grasp.pop("width_m", None)
        for e in d["events"]:
            e.pop("width_m", None)
        d.pop("plan_id")
    else:
        d["plan_id"] = plan_id_of(d)
    return d


def _to_world_axes_part_frame(d: dict[str, Any]) -> None:
    """Part-frame values of ``d`` in the frame with the world's axes at the final pose:
    for a turn R, ``T_O_B = [[R, 0], [0, 1]]`` (``io/plan_versions.py``)."""
    d["frames"]["part"] = OLD_PART_FRAME
    if d["disassembly"] is None:
        return
    T_old_body = np.eye(4)
    T_old_body[:3, :3] = np.asarray(d["disassembly"]["T_world_assembly"], float)[:3, :3]
    T_body_old = T_old_body.T

    def pose(rows: Any) -> list:
        return (np.asarray(rows, float) @ T_body_old).tolist()

    def grasp(g: dict[str, Any]) -> None:
        g["T_part_tcp"] = (T_old_body @ np.asarray(g["T_part_tcp"], float)).tolist()

    for path in d["disassembly"]["paths"]:
        path["removal_poses"] = [pose(T) for T in path["removal_poses"]]
    for st in d["steps"]:
        st["T_world_staged"] = pose(st["T_world_staged"])
        grasp(st["grasp"])
    for p in d.get("parts") or []:
        p["T_world_final"] = pose(p["T_world_final"])
        if p["T_world_staged"] is not None:
            p["T_world_staged"] = pose(p["T_world_staged"])
        if p["grasp"] is not None:
            grasp(p["grasp"])
