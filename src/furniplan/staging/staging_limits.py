"""Staging limits: where an arm can pick a part up from the floor (its reach model,
the margins kept around its base, how far its tool reaches below the TCP), and the
floor parts wait on (``StagingFloor``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.config import TOOL_LENGTH_M
from furniplan.grasps.grasp import Grasp
from furniplan.robot.arm import arm_model
from furniplan.robot.tool import ParallelJawTool, VacuumTool

# The UR5's numbers (data-sheet reach, DH d1) used when no reach predicate is given.
_UR5 = arm_model("ur5")


@dataclass(frozen=True)
class StagingLimits:
    """Where a grasp point may lie around an arm base, metres.

    reach_m: largest distance from the shoulder (base + shoulder height along
        the base z axis) to the flange, the flange being ``tool_length_m``
        above the grasp point.
    reach_margin_m: kept back from that reach.
    shoulder_height_m: the shoulder's height above the base frame (UR5: d1).
    tool_length_m: from the flange to the cup face.
    min_radius_m: smallest horizontal distance of the grasp point from the
        base axis (the wrist cannot fold onto the base).
    base_keepout_m: footprints stay this far from every base axis (the
        pedestal and the base housing).
    preferred_radius_m: grasp points are sought first at this distance from
        the base axis, on the side away from the assembly.
    tip_below_tcp_m: how far the tool reaches below the TCP, pointing down
        (parallel jaws: to the fingertips); that stays ``tip_clearance_m`` above
        the floor, so the fingers have room beside the staged part.
    jaws: the arm's parallel-jaw tool, if it has one: the part then lies on any
        stable flat side with the grasp axis level and the approach from above,
        not necessarily vertical, every finger shape ``tip_clearance_m`` above
        the floor (``resting.tool_resting_rotation``).
    cup: the arm's suction cup, if it has one: a part that does not lie stable with
        the cup's face straight up lies on another flat side, the cup tilted, its
        shapes ``tip_clearance_m`` above the floor.
    min_tip_deg: a staged part must be tilted this far before it falls
        (``Tolerances.staged_tip_rad``).
    racks: a part the bare floor would hold only balanced may wait standing in a
        staging rack (``rack.py``).
    """

    reach_m: float = _UR5.nominal_reach_m
    reach_margin_m: float = 0.05
    shoulder_height_m: float = _UR5.shoulder_height_m
    tool_length_m: float = TOOL_LENGTH_M
    min_radius_m: float = 0.2
    base_keepout_m: float = 0.12
    preferred_radius_m: float = 0.45
    tip_below_tcp_m: float = 0.0
    tip_clearance_m: float = 0.003
    jaws: ParallelJawTool | None = None
    cup: VacuumTool | None = None
    min_tip_deg: float = 10.0
    racks: bool = True


Reachable = Callable[[str, NDArray[np.float64], Grasp], bool]
"""(arm, T_world_tcp, grasp) → whether the arm picks the part there with that grasp."""


@dataclass(frozen=True)
class StagingFloor:
    """Where parts may wait, and how spots are sought there.

    bases: arm name → (4, 4) base pose in the world.
    clearance_m: least gap between a footprint and the assembly's footprint,
        and between footprints.
    limits: the reach model (or one per arm: the arms' tools differ);
    reachable: optional exact test ``(arm, T_world_tcp, grasp) → bool``
        (inverse kinematics), tried on spots the reach model accepts.
    yaw_steps: turns about z tried; grid_step_m: spacing of grasp-point spots.
    regions: rectangles (x_min, y_min, x_max, y_max) a staged footprint must lie
        within, one of them (empty: anywhere, or on ``table``).
    table: the table top (x_min, y_min, x_max, y_max) parts wait on when no regions
        are given: wholly on it where a part fits, else overhanging its edge
        (``support.OVERHANG_INSET_M``); None: the floor, anywhere.
    fixed: the cell's obstacles as (name, footprint polygon (n, 2)): footprints
        keep ``clearance_m`` from them.
    clear: optional exact test ``(part name, T_world_part) → bool``: whether the part
        staged there keeps clear of every arm at rest (where the arms start, and an
        idle arm waits); tried on spots the reach test accepts.
    memo: where earlier stagings on this same floor, with the same assembly, order
        and paths, put each part: a part's spot depends only on it and on the parts
        staged before it, so it is kept by theirs and its (name, arm, grasp) in order
        (``stage_parts`` fills it); None: not kept.
    """

    bases: Mapping[str, NDArray[np.float64]]
    clearance_m: float = 0.05
    limits: StagingLimits | Mapping[str, StagingLimits] = field(default_factory=StagingLimits)
    reachable: Reachable | None = None
    yaw_steps: int = 24
    grid_step_m: float = 0.025
    regions: tuple[tuple[float, float, float, float], ...] = ()
    table: tuple[float, float, float, float] | None = None
    fixed: tuple[tuple[str, NDArray[np.float64]], ...] = ()
    clear: Callable[[str, NDArray[np.float64]], bool] | None = None
    memo: dict[bytes, object] | None = field(default=None, compare=False)

    def limits_of(self, arm: str) -> StagingLimits:
        """The reach model of ``arm``."""
        return self.limits if isinstance(self.limits, StagingLimits) else self.limits[arm]
