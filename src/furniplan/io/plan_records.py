"""plan.json's records of a plan's values, each to and from its plain dict: an arm's
segment, a grasp, an event (a tool change's extra fields), a rack's wall, the tool
choice."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from furniplan.grasps.grasp import Grasp
from furniplan.io.disassembly_json import as_array
from furniplan.plan import Event, RackWall, Segment, ToolChoice


def segment_dict(s: Segment) -> dict[str, Any]:
    return {
        "arm": s.arm,
        "kind": s.kind,
        "part": s.part,
        "times_s": s.times.tolist(),
        "q_rad": s.q.tolist(),
    }


def segment_from(d: dict[str, Any]) -> Segment:
    return Segment(
        arm=d["arm"],
        kind=d["kind"],
        times=as_array(d["times_s"]),
        q=as_array(d["q_rad"]).reshape(-1, 6),
        part=d["part"],
    )


def grasp_dict(g: Grasp) -> dict[str, Any]:
    return {"T_part_tcp": g.T_part_tcp.tolist(), "face": g.face_index, "width_m": g.width_m}


def grasp_from(d: dict[str, Any]) -> Grasp:
    return Grasp(as_array(d["T_part_tcp"]), int(d["face"]), float(d.get("width_m", 0.0)))


def change_dict(e: Event) -> dict[str, Any]:
    return {"from_tool": e.from_tool, "tool": e.tool, "duration_s": e.duration_s}


def event_from(e: dict[str, Any]) -> Event:
    return Event(
        e["time_s"], e["arm"], e["kind"], e["part"], float(e.get("width_m", 0.0)),
        str(e.get("tool", "")), str(e.get("from_tool", "")), float(e.get("duration_s", 0.0)),
    )  # fmt: skip


def tool_choice_dict(choice: ToolChoice | None) -> dict[str, Any] | None:
    if choice is None:
        return None
    return {
        "chosen": choice.chosen,
        "rejected": [{"tools": t, "status": st, "reason": why} for t, st, why in choice.rejected],
    }


def tool_choice_from(d: dict[str, Any] | None) -> ToolChoice | None:
    if d is None:
        return None
    rejected = tuple((r["tools"], r["status"], r["reason"]) for r in d["rejected"])
    return ToolChoice(d["chosen"], rejected)


def wall_dict(w: RackWall) -> dict[str, Any]:
    return {
        "name": w.name,
        "T_world_box": w.T_world_box.tolist(),
        "half_extents_m": [float(v) for v in w.half_extents_m],
    }


def wall_from(d: Mapping[str, Any]) -> RackWall:
    return RackWall(d["name"], as_array(d["T_world_box"]), np.asarray(d["half_extents_m"], float))
