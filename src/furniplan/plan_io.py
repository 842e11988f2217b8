"""The JSON form of plans: ``Plan`` and ``DisassemblyPlan`` to and from plain dicts.

Poses are written as 4×4 row-major nested lists (``T_world_part`` maps part to
world coordinates); lengths are metres, angles radians, times seconds. The
format carries ``format_version``; see docs/plan-format.md.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from furniplan.errors import BlueprintError
from furniplan.output.files import write_atomic
from furniplan.plan import PLAN_FORMAT_VERSION, Event, Grasp, Plan, Segment, Step
from furniplan.sequence.plan import DisassemblyPlan, RemovalPath, SequenceStats


def _arr(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def disassembly_to_dict(plan: DisassemblyPlan) -> dict[str, Any]:
    return {
        "removal_order": list(plan.removal_order),
        "assembly_order": list(plan.assembly_order),
        "strategy": plan.strategy,
        "contact_rule": plan.contact_rule,
        "T_world_assembly": plan.T_world_assembly.tolist(),
        "paths": [
            {
                "part": p.part,
                "kind": p.kind,
                "direction": p.direction.tolist(),
                "obstacles": list(p.obstacles),
                "removal_poses": p.poses.tolist(),
            }
            for p in plan.paths
        ],
        "stats": {
            "nodes_expanded": plan.stats.nodes_expanded,
            "collision_checks": plan.stats.collision_checks,
            "rrt_calls": plan.stats.rrt_calls,
            "time_s": dict(plan.stats.time_s),
        },
    }


def disassembly_from_dict(d: dict[str, Any]) -> DisassemblyPlan:
    s = d["stats"]
    return DisassemblyPlan(
        removal_order=tuple(d["removal_order"]),
        paths=tuple(
            RemovalPath(
                part=p["part"],
                poses=_arr(p["removal_poses"]),
                kind=p["kind"],
                direction=_arr(p["direction"]),
                obstacles=tuple(p["obstacles"]),
            )
            for p in d["paths"]
        ),
        strategy=d["strategy"],
        contact_rule=d["contact_rule"],
        T_world_assembly=_arr(d["T_world_assembly"]),
        stats=SequenceStats(
            nodes_expanded=s["nodes_expanded"],
            collision_checks=s["collision_checks"],
            rrt_calls=s["rrt_calls"],
            time_s={k: float(v) for k, v in s["time_s"].items()},
        ),
    )


def _segment_to_dict(s: Segment) -> dict[str, Any]:
    return {
        "arm": s.arm,
        "kind": s.kind,
        "part": s.part,
        "times_s": s.times.tolist(),
        "q_rad": s.q.tolist(),
    }


def _segment_from_dict(d: dict[str, Any]) -> Segment:
    return Segment(
        arm=d["arm"],
        kind=d["kind"],
        times=_arr(d["times_s"]),
        q=_arr(d["q_rad"]).reshape(-1, 6),
        part=d["part"],
    )


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    return {
        "format": "furniplan-plan",
        "format_version": PLAN_FORMAT_VERSION,
        "units": {"length": "m", "angle": "rad", "time": "s", "pose": "4x4 row-major"},
        "status": plan.status,
        "reason": plan.reason,
        "assembly": plan.assembly,
        "source": plan.source,
        "workcell": {
            "arm_model": plan.arm_model,
            "T_world_base": {k: v.tolist() for k, v in plan.T_world_base.items()},
        },
        "disassembly": None if plan.disassembly is None else disassembly_to_dict(plan.disassembly),
        "steps": [
            {
                "index": st.index,
                "part": st.part,
                "arm": st.arm,
                "hold_arm": st.hold_arm,
                "grasp": {"T_part_tcp": st.grasp.T_part_tcp.tolist(), "face": st.grasp.face_index},
                "T_world_staged": st.T_world_staged.tolist(),
                "start_s": st.start_s,
                "end_s": st.end_s,
                "segments": [_segment_to_dict(s) for s in st.segments],
            }
            for st in plan.steps
        ],
        "events": [
            {"time_s": e.time_s, "arm": e.arm, "kind": e.kind, "part": e.part} for e in plan.events
        ],
        "stats": dict(plan.stats),
    }


def plan_from_dict(d: dict[str, Any]) -> Plan:
    return Plan(
        status=d["status"],
        reason=d["reason"],
        assembly=d["assembly"],
        source=d["source"],
        arm_model=d["workcell"]["arm_model"],
        T_world_base={k: _arr(v) for k, v in d["workcell"]["T_world_base"].items()},
        disassembly=None if d["disassembly"] is None else disassembly_from_dict(d["disassembly"]),
        steps=tuple(
            Step(
                index=st["index"],
                part=st["part"],
                arm=st["arm"],
                hold_arm=st["hold_arm"],
                grasp=Grasp(
                    T_part_tcp=_arr(st["grasp"]["T_part_tcp"]), face_index=st["grasp"]["face"]
                ),
                T_world_staged=_arr(st["T_world_staged"]),
                segments=tuple(_segment_from_dict(s) for s in st["segments"]),
                start_s=float(st["start_s"]),
                end_s=float(st["end_s"]),
            )
            for st in d["steps"]
        ),
        events=tuple(Event(e["time_s"], e["arm"], e["kind"], e["part"]) for e in d["events"]),
        stats={k: float(v) for k, v in d["stats"].items()},
    )


def write_plan(plan: Plan, path: Path) -> Path:
    """Write ``plan`` as JSON (atomically) and return the path."""
    return write_atomic(path, json.dumps(plan_to_dict(plan), indent=1))


def read_plan(path: Path) -> Plan:
    """Read a plan written by ``write_plan``; a bad file raises BlueprintError."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise BlueprintError(f"{path}: no such plan file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BlueprintError(f"{path}: not a readable JSON plan ({e})") from None
    if not isinstance(data, dict) or data.get("format") != "furniplan-plan":
        raise BlueprintError(f"{path}: not a furniplan plan (no 'format': 'furniplan-plan')")
    if data.get("format_version") != PLAN_FORMAT_VERSION:
        raise BlueprintError(
            f"{path}: plan format version {data.get('format_version')!r}; this furniplan reads "
            f"{PLAN_FORMAT_VERSION!r}: re-run `furniplan plan` to remake it"
        )
    try:
        return plan_from_dict(data)
    except (KeyError, TypeError, ValueError) as e:
        raise BlueprintError(f"{path}: plan file is missing or has a bad field ({e})") from None
