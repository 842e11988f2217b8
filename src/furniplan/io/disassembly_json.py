"""The JSON form of a disassembly plan (the sequence): to and from plain dicts, as
plan.json's ``disassembly`` holds it (docs/plan-format.md)."""

from __future__ import annotations

from typing import Any

import numpy as np

from furniplan.sequence.plan import DisassemblyPlan, RemovalPath, SequenceStats


def as_array(x: Any) -> np.ndarray:
    """``x`` (nested lists of numbers, as JSON holds them) as a float array."""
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
                poses=as_array(p["removal_poses"]),
                kind=p["kind"],
                direction=as_array(p["direction"]),
                obstacles=tuple(p["obstacles"]),
            )
            for p in d["paths"]
        ),
        strategy=d["strategy"],
        contact_rule=d["contact_rule"],
        T_world_assembly=as_array(d["T_world_assembly"]),
        stats=SequenceStats(
            nodes_expanded=s["nodes_expanded"],
            collision_checks=s["collision_checks"],
            rrt_calls=s["rrt_calls"],
            time_s={k: float(v) for k, v in s["time_s"].items()},
        ),
    )
