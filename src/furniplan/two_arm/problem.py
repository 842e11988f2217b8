"""``Problem``: what one two-arm plan is about, fixed while it is planned: the
assembly in the plan's frame, its contacts, the order and finishing paths, the cell,
the arms' kinematics, the part shapes the checks use and the motion step."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.config import PlanConfig, Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.statics import StaticModel, static_model
from furniplan.two_arm.part_shapes import PartShape, part_shapes


@dataclass(frozen=True, eq=False)
class Problem:
    """The fixed inputs of one two-arm plan.

    assembly: in the plan's frame (``sequence.T_world_assembly`` applied).
    contacts: its contact graph. sequence: the order and finishing paths.
    workcell: the arms, their bases and tools. config: the run's options.
    shapes: part name → collision data in the part's frame.
    kin: arm name → its kinematics (base and tool included).
    step_m: the motion step, metres: the tolerance's, and never more than half
        the thinnest part.
    statics: the assembly's masses and contact patches, for whether a partial
        assembly stays put (``steadiness.py``).
    """

    assembly: Assembly
    contacts: ContactGraph
    sequence: DisassemblyPlan
    workcell: Workcell
    config: PlanConfig
    shapes: Mapping[str, PartShape]
    kin: Mapping[str, ArmKinematics]
    step_m: float
    statics: StaticModel

    @classmethod
    def build(
        cls,
        assembly: Assembly,
        contacts: ContactGraph,
        sequence: DisassemblyPlan,
        workcell: Workcell,
        config: PlanConfig,
    ) -> Problem:
        """The problem of planning ``sequence`` for ``assembly`` (already in the plan's
        frame) in ``workcell``."""
        tol = config.tolerances
        thinnest = min(p.thickness_m for p in assembly.parts)
        return cls(
            assembly,
            contacts,
            sequence,
            workcell,
            config,
            part_shapes(assembly),
            {a: workcell.kinematics(a) for a in workcell.arm_names},
            min(tol.arm_motion_step_m, tol.motion_step_fraction * thinnest),
            static_model(assembly, config, contacts),
        )

    @property
    def tol(self) -> Tolerances:
        return self.config.tolerances

    @property
    def order(self) -> tuple[str, ...]:
        return self.sequence.assembly_order

    def other(self, arm: str) -> str:
        return next(a for a in self.workcell.arm_names if a != arm)

    def final_pose(self, name: str) -> NDArray[np.float64]:
        """(4, 4) ``T_world_part`` of part ``name`` home in the assembly."""
        return self.sequence.finishing_path(name)[-1]

    def part_reach_m(self, name: str, T_tcp_part: NDArray[np.float64]) -> float:
        """Farthest point of part ``name`` from the TCP when held with ``T_tcp_part``."""
        hull = self.shapes[name].hull
        pts = hull @ T_tcp_part[:3, :3].T + T_tcp_part[:3, 3]
        return float(np.linalg.norm(pts, axis=1).max())
