"""ROS 2 trajectories: per arm, one ``trajectory_msgs/msg/JointTrajectory`` per segment.

Joint names are ``ur_robot_driver``'s with the arm's prefix (``a_``, ``b_``
by default, as a two-arm description names them). Each trajectory's points
are the segment's own waypoints, ``time_from_start`` counted from the
segment's start (``start_s`` on the plan's clock); send them in order, one
goal per segment, to the arm's ``scaled_joint_trajectory_controller``, each at
its start time. Positions only: the controller then interpolates linearly,
as the plan does. Tool events and hand-overs are separate lists with their
times; a tool event names the ``ur_msgs/srv/SetIO`` call that performs it
(pins 16 and 17 are the tool outputs). A tool change is two tool events: a
``tool_release`` (the changer's lock output low) as the arm docks and a
``tool_lock`` (high, with the new tool's TCP offset) as the change ends.
"""

from __future__ import annotations

from typing import Any

import yaml

from furniplan.io.export.handover import Handover
from furniplan.io.export.io_map import ArmIO
from furniplan.io.export.sampler import UR_JOINTS
from furniplan.io.export.source import PlanSource
from furniplan.plan_timeline import TOOL_ON

ROS2_FORMAT_VERSION = "1.1"
SET_IO_DIGITAL_OUT, TOOL_PIN_OFFSET = 1, 16  # ur_msgs/srv/SetIO: fun, first tool pin


def duration(seconds: float) -> dict[str, int]:
    """builtin_interfaces/msg/Duration of ``seconds`` (>= 0), to the nanosecond."""
    ns = int(round(seconds * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _trajectory(names: list[str], times, q) -> dict[str, Any]:
    t0 = float(times[0])
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(names),  # a copy each: no YAML anchors
        "points": [
            {"positions": [float(v) for v in row], "time_from_start": duration(float(t) - t0)}
            for t, row in zip(times, q, strict=True)
        ],
    }


def ros2_document(
    source: PlanSource, arm: str, prefix: str, io: ArmIO, found: tuple[Handover, ...]
) -> dict[str, Any]:
    plan, tool = source.plan, source.tools[arm]
    names = [prefix + j for j in UR_JOINTS]
    segments = [
        {
            "index": k,
            "kind": seg.kind,
            "part": seg.part,
            "start_s": seg.start_s,
            "trajectory": _trajectory(names, seg.times, seg.q),
        }
        for k, seg in enumerate(plan.segments(arm))
    ]
    tool_events = []
    tools = source.tool_set(arm)
    lock = source.changer_lock_out(arm)
    for e in plan.events:
        if e.arm == arm and e.kind == "tool_change":  # the changer's lock: low, then high
            tool_events.append(
                {"time_s": e.time_s, "kind": "tool_release", "part": e.part, "tool": e.from_tool,
                 "set_io": {"fun": SET_IO_DIGITAL_OUT, "pin": lock, "state": 0.0}}
            )  # fmt: skip
            new = tools[e.tool]
            tool_events.append(
                {"time_s": e.time_s + e.duration_s, "kind": "tool_lock", "part": e.part,
                 "tool": e.tool, "tcp_offset_m": [0.0, 0.0, new.length_m],
                 "set_io": {"fun": SET_IO_DIGITAL_OUT, "pin": lock, "state": 1.0}}
            )  # fmt: skip
        elif e.arm == arm and e.kind in TOOL_ON:
            event: dict[str, Any] = {"time_s": e.time_s, "kind": e.kind, "part": e.part}
            on = tool  # the tool on the arm then (it may change its tool in the plan)
            if tools:
                on = tools[plan.tool_spec_at(arm, e.time_s) or next(iter(tools))]
            if on.is_suction:
                event["set_io"] = {
                    "fun": SET_IO_DIGITAL_OUT,
                    "pin": TOOL_PIN_OFFSET + io.vacuum_out,
                    "state": 1.0 if TOOL_ON[e.kind] else 0.0,
                }
            tool_events.append(event)
    return {
        "format": "furniplan-ros2-trajectories",
        "format_version": ROS2_FORMAT_VERSION,
        "plan": source.name,
        "arm": arm,
        "prefix": prefix,
        "tool": {"kind": tool.kind, "tcp_offset_m": [0.0, 0.0, tool.length_m]},
        "joint_names": list(names),
        "segments": segments,
        "tool_events": tool_events,
        "handovers": [
            {
                "time_s": max(h.time_s, 0.0),
                "role": "signal" if h.signaller == arm else "wait",
                "label": h.label,
            }
            for h in found
            if arm in (h.signaller, h.waiter)
        ],
    }


def ros2_text(doc: dict[str, Any]) -> str:
    header = (
        f"# furniplan ROS 2 trajectories {ROS2_FORMAT_VERSION}: arm {doc['arm']} of plan "
        f"{doc['plan']!r}; segments[].trajectory is a trajectory_msgs/msg/JointTrajectory\n"
    )
    return header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
