"""What an arm carries at each moment, as a UR controller's ``set_payload`` needs it.

A controller computes its arm's dynamics and its protective stops from the payload:
the mass on the flange and its centre of gravity in the flange frame. furniplan sets
it at the start (the tool alone), after each grip (the tool and the part), after each
let go (the tool alone) and after each tool change (the new tool alone).

Masses are the plan's: a tool's from its cell (``Workcell.tool_mass``: the cell file's
``mass_kg``, else the tool's own), a part's its volume at the plan's density. A part's
centre of mass is its body frame's origin (the volume centroid), placed by the arm's
forward kinematics at the grip: on the staging pose for the pick, at its final pose for
a hold of a part already home. A tool's centre of gravity is taken halfway from the
flange to its tool centre point: the plan does not model how a tool's mass lies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.output.frame import final_pose
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline
from furniplan.robot.tool_specs import tool_from_dict
from furniplan.robot.workcell import Workcell


@dataclass(frozen=True)
class Payload:
    """mass_kg: on the flange; cog_m: (3,) its centre of gravity in the flange frame."""

    mass_kg: float
    cog_m: tuple[float, float, float]


class ArmPayloads:
    """Arm ``arm``'s payload at each of its tool events, from the plan, its cell and its
    assembly (in the plan's frame)."""

    def __init__(self, plan: Plan, cell: Workcell, assembly: Assembly, arm: str) -> None:
        self.plan, self.cell, self.assembly, self.arm = plan, cell, assembly, arm
        self.timeline = PlanTimeline(plan)
        self.steps = {st.part: st for st in plan.steps}
        self.home = self.timeline.home_s()

    def tool_only(self, time_s: float) -> Payload:
        """The tool on the arm at ``time_s`` (a change counts once it ends)."""
        mass, cog = self._tool(time_s)
        return Payload(mass, _point(cog))

    def gripping(self, part: str, time_s: float) -> Payload:
        """The tool and ``part``, gripped at ``time_s``."""
        tool_kg, tool_cog = self._tool(time_s)
        part_kg = self.assembly.part(part).volume_m3 * self.plan.density_kg_m3
        com = self._part_in_flange(part, time_s)
        total = tool_kg + part_kg
        return Payload(total, _point((tool_kg * tool_cog + part_kg * com) / total))

    def _tool(self, time_s: float) -> tuple[float, NDArray[np.float64]]:
        tool = tool_from_dict(self.plan.tool_at(self.arm, time_s))
        return self.cell.tool_mass(tool), np.array([0.0, 0.0, 0.5 * tool.length_m])

    def _part_in_flange(self, part: str, time_s: float) -> NDArray[np.float64]:
        """(3,) the part's centre of mass in the flange frame as the arm grips it: on its
        staging pose before its placing arm has brought it home, else at its final pose."""
        step = self.steps[part]
        picks = step.arm == self.arm and time_s < self.home[part]
        T_world_part = step.T_world_staged if picks else final_pose(self.assembly, self.plan, part)
        T_world_flange = self.cell.kinematics(self.arm).flange(self.timeline.q(self.arm, time_s))
        return np.asarray(np.linalg.solve(T_world_flange, T_world_part[:, 3])[:3])


def _point(v: NDArray[np.float64]) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])
