"""What each vacuum cup of a plan must carry, along the plan's own timed motion.

For every segment in which an arm's cup carries the part it placed (``lift``,
``carry``, ``insert``), each sample's load is the part's weight and its
acceleration there (from the part's centre of mass along the timed samples), and
at the insertion's end the push the cup delivers along the part's last motion;
``grasps.suction.hold`` says how much of the cup's pull that uses. A peak above 1
means the vacuum would not hold the part where the plan moves it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.poses import invert
from furniplan.grasps.suction.hold import (
    DEFAULT_HOLD,
    CarriedPart,
    SuctionHold,
    hold_at,
    path_loads,
)
from furniplan.plan import CARRIED_KINDS, Plan
from furniplan.robot.arm import arm_model
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool import VacuumTool
from furniplan.robot.tool_specs import tool_from_dict

PUSH_N = 20.0
"""The insertion push (N) the planner gives every placement (``PlanConfig``)."""


@dataclass(frozen=True)
class SegmentLoad:
    """The peak of one carried segment: ``ratio`` of the cup's pull its load needs
    (≤ 1 holds), at ``time_s``, with the numbers behind it."""

    step: int
    part: str
    arm: str
    kind: str
    time_s: float
    ratio: float
    need_n: float
    pull_n: float
    cup: str

    def text(self, hold: SuctionHold) -> str:
        return (
            f"step {self.step} part {self.part!r}, arm {self.arm}'s {self.cup} ({self.kind} "
            f"at {self.time_s:.2f} s): needs {self.need_n:.0f} N of the {self.pull_n:.0f} N "
            f"its vacuum pulls at {hold.vacuum_kpa:g} kPa ({self.ratio:.2f} of it, "
            f"safety factor {hold.safety:g})"
        )


def plan_hold(plan: Plan) -> SuctionHold:
    """The holding model at the plan's vacuum (``--vacuum``), or at the one cups are
    rated at when the plan set none."""
    return hold_at(plan.vacuum_kpa) or DEFAULT_HOLD


def cup_loads(plan: Plan, assembly: Assembly) -> tuple[SegmentLoad, ...]:
    """The peak load of every segment a cup carries its part in, in plan order, at the
    plan's vacuum (``plan_hold``)."""
    hold = plan_hold(plan)
    out = []
    for step in plan.steps:
        # The tool the arm picks the part with (its step's, in a plan with tool changes).
        picked = [s.start_s for s in step.segments if s.arm == step.arm and s.part == step.part]
        t = picked[0] if picked else step.start_s
        if plan.tool_kind(step.arm, t) != "suction":
            continue
        record = plan.tool_at(step.arm, t)
        # Plans before 2.0 record one cup for both arms, in the workcell's tool.
        tool = (
            tool_from_dict(record)
            if record
            else VacuumTool(length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m)
        )
        assert isinstance(tool, VacuumTool)
        kin = ArmKinematics(
            arm_model(plan.model_of(step.arm)), plan.T_world_base[step.arm], tool.T_flange_tcp
        )
        mass = assembly.part(step.part).volume_m3 * plan.density_kg_m3
        # The part frame's origin is its centroid.
        carried = CarriedPart(mass, invert(step.grasp.T_part_tcp)[:3, 3])
        for seg in step.segments:
            if seg.arm == step.arm and seg.part == step.part and seg.kind in CARRIED_KINDS:
                push = PUSH_N if seg.kind == "insert" else 0.0
                _, moving = path_loads(kin, tool, hold, carried, (seg.times, seg.q), push)
                k = int(np.argmax(moving.ratio))
                out.append(
                    SegmentLoad(
                        step.index,
                        step.part,
                        step.arm,
                        seg.kind,
                        float(seg.times[k]),
                        float(moving.ratio[k]),
                        float(moving.need_n[k]),
                        moving.pull_n,
                        tool.label,
                    )  # fmt: skip
                )
    return tuple(out)
