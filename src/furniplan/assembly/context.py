"""``PlanContext``: what every placement of one plan shares: the assembly in the
plan's frame, the arms' kinematics and collision models, the part shapes, the
motion resolution, and the counters of work done."""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.assembly.part_shapes import Carried, PartShape, part_shapes
from furniplan.assembly.scene import ArmScene, Counters
from furniplan.config import PlanConfig
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.motion.joint_path import plan_joint_path, segment_free
from furniplan.motion.ompl_query import seed_for
from furniplan.motion.result import MotionResult
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool import ParallelJawTool
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan

PRE_GRASP_M = 0.10
"""Pre-grasp and lift distance: how far the tool stands back from (or lifts) the part."""

RETRACT_M = 0.10
"""How far the tool backs off along its axis after releasing a part."""

SUCTION_S = 0.3
"""Time for the vacuum to build up or vent."""

TOOL_SPEED_M_S = 0.25
"""Largest tool speed along straight tool lines near contact: the whole insert, and the
stretch of an approach, lift, retract or entry line within ``CONTACT_ZONE_M`` of where
the tool or the part touches (UR's default linear speed)."""

FREE_TOOL_SPEED_M_S = 1.0
"""Largest tool speed along the rest of a straight tool line, away from contact (the
UR5's rated tool speed; the joint speed limits apply too)."""

CONTACT_ZONE_M = 0.03
"""How far from a contact a straight tool line keeps ``TOOL_SPEED_M_S``."""

FLOOR_SLACK_M = 1.0e-4
"""A carried part may reach this far below the floor (a staged part lies on it)."""

RETRY_FACTOR = 3.0
"""The fine search, after the coarse one failed, has this many times the budget."""

COARSE_MARGIN_M = 0.015
"""Joint paths are first searched with every clearance grown by this margin and checked
twice as coarsely (a point moving 2 * margin between checks stays within the margin of
one of them); the result is then verified at the fine step without margin."""


@dataclass(frozen=True, eq=False)
class ArmState:
    """One arm at one moment: its configuration q (6,) and the part it holds, if any.

    holding: (part name, T_tcp_part (4, 4)) or None.
    grip_m: the width of the part its jaws last closed on (0: suction, or none yet).
    """

    q: NDArray[np.float64]
    holding: tuple[str, NDArray[np.float64]] | None = None
    grip_m: float = 0.0


@dataclass(eq=False)
class PlanStats:
    """Counters and times per phase of one plan."""

    counters: Counters = field(default_factory=Counters)
    rrt_queries: int = 0
    direct_paths: int = 0
    rrt_failures: int = 0
    restarts: int = 0
    regrasps: int = 0
    time_s: dict[str, float] = field(default_factory=dict)

    @contextmanager
    def timed(self, phase: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.time_s[phase] = self.time_s.get(phase, 0.0) + time.perf_counter() - t0


class PlanContext:
    """Shared pieces of one two-arm plan (stateful: collision models and counters)."""

    def __init__(
        self,
        assembly: Assembly,
        plan: DisassemblyPlan,
        workcell: Workcell,
        config: PlanConfig,
        contacts: ContactGraph | None = None,
    ) -> None:
        self.assembly = assembly
        self.contacts = contacts
        self.plan = plan
        self.workcell = workcell
        self.config = config
        self.tol = config.tolerances
        self.shapes: dict[str, PartShape] = part_shapes(assembly)
        self.kin: dict[str, ArmKinematics] = {a: workcell.kinematics(a) for a in workcell.arm_names}
        self.arms: dict[str, ArmCollisionModel] = {
            a: workcell.collision_model(a) for a in workcell.arm_names
        }
        self.coarse_arms: dict[str, ArmCollisionModel] = {
            a: workcell.collision_model(a, margin_m=COARSE_MARGIN_M) for a in workcell.arm_names
        }
        self.grips: dict[str, float] = {a: 0.0 for a in workcell.arm_names}
        self._grip_models: dict[tuple[str, float], tuple[ArmCollisionModel, ...]] = {
            (a, 0.0): (self.arms[a], self.coarse_arms[a]) for a in workcell.arm_names
        }
        self.model = workcell.arm
        self.stats = PlanStats()
        # Staging by (arms, grasps): attempts that change other choices ask again.
        self.staging_cache: dict[bytes, Mapping[str, NDArray[np.float64]] | Exception] = {}
        # The next arm's sampled finishing paths by (part, arm, grasp): see next_arm.py.
        self.next_arm_cache: dict[tuple[str, str, bytes, float], tuple[tuple, int]] = {}
        # Hold grasps for a regrasp by (tool, parts placed, next part): see regrasp.py.
        self.hold_grasp_cache: dict[tuple[str, tuple[str, ...], str], list] = {}
        # The motion step: the tolerance, and never more than half the thinnest part.
        thinnest = min(p.thickness_m for p in assembly.parts)
        self.step_m = min(self.tol.arm_motion_step_m, self.tol.motion_step_fraction * thinnest)

    def arm_model(self, arm: str, grip_m: float, coarse: bool = False) -> ArmCollisionModel:
        """Arm ``arm``'s collision model with its tool holding a part ``grip_m`` wide
        (parallel jaws: each finger over its travel from open to closed on the part)."""
        key = (arm, round(float(grip_m), 4))
        models = self._grip_models.get(key)
        if models is None:
            tool = self.workcell.tool_for_grip(arm, grip_m)
            models = self._grip_models[key] = (
                self.workcell.collision_model(arm, tool=tool),
                self.workcell.collision_model(arm, margin_m=COARSE_MARGIN_M, tool=tool),
            )
        return models[1 if coarse else 0]

    def open_arm_model(self, arm: str, grip_m: float, coarse: bool = False) -> ArmCollisionModel:
        """Arm ``arm``'s collision model with its jaws open around a part ``grip_m``
        wide, as they come to it or leave it (every finger shape at the opening)."""
        key = (arm, -round(float(grip_m), 4))  # apart from the travel models of the same width
        models = self._grip_models.get(key)
        if models is None:
            tool = self.workcell.tool_of(arm)
            assert isinstance(tool, ParallelJawTool)
            tool = tool.with_opening(tool.approach_width_m(grip_m))
            models = self._grip_models[key] = (
                self.workcell.collision_model(arm, tool=tool),
                self.workcell.collision_model(arm, margin_m=COARSE_MARGIN_M, tool=tool),
            )
        return models[1 if coarse else 0]

    def set_grip(self, arm: str, grip_m: float) -> float:
        """Model arm ``arm``'s tool from now on as holding a part ``grip_m`` wide;
        returns the width it was modelled at before."""
        prev = self.grips[arm]
        self.arms[arm] = self.arm_model(arm, grip_m)
        self.coarse_arms[arm] = self.arm_model(arm, grip_m, coarse=True)
        self.grips[arm] = float(grip_m)
        return prev

    def other(self, arm: str) -> str:
        return next(a for a in self.workcell.arm_names if a != arm)

    def part_reach_m(self, name: str, T_tcp_part: NDArray[np.float64]) -> float:
        """Farthest point of part ``name`` from the TCP when held with ``T_tcp_part``."""
        hull = self.shapes[name].hull
        pts = hull @ T_tcp_part[:3, :3].T + T_tcp_part[:3, 3]
        return float(np.linalg.norm(pts, axis=1).max())

    def resolution_rad(self, arm: str, extra_radius_m: float = 0.0) -> float:
        """Euclidean joint step with no arm point (nor carried-part point within
        ``extra_radius_m`` of the TCP) moving more than ``step_m``: the displacement
        bound is sum_i |dq_i| R_i <= |dq| |R| (Cauchy-Schwarz)."""
        coll = self.arms[arm]
        radii = np.array(
            [coll.max_displacement(np.zeros(6), np.eye(6)[i], extra_radius_m) for i in range(6)]
        )
        return self.step_m / float(np.linalg.norm(radii))

    def scene(
        self,
        arm: str,
        q_other: NDArray[np.float64] | None,
        parts: Mapping[str, NDArray[np.float64]],
        *,
        phase: str,
        touching: Sequence[str] = (),
        carried: tuple[str, NDArray[np.float64]] | None = None,
        carried_free: bool = False,
        coarse: bool = False,
    ) -> ArmScene:
        """The validity test of ``arm`` with the other arm at ``q_other`` among ``parts``
        (``coarse``: every clearance grown by ``COARSE_MARGIN_M``; ``q_other`` None:
        the other arm left out)."""
        held = None if carried is None else Carried(self.shapes[carried[0]], carried[1])
        arms = self.coarse_arms if coarse else self.arms
        moving = arms[arm]
        if touching and isinstance(self.workcell.tool_of(arm), ParallelJawTool):
            # Jaws come to a part, or leave it, open around it: every shape of the tool,
            # the pads too, must clear it (a cup only touches its face).
            moving = self.open_arm_model(arm, self.grips[arm], coarse)
            touching = ()
        return ArmScene(
            moving,
            None if q_other is None else arms[self.other(arm)],
            q_other,
            self.shapes,
            parts,
            touching=touching,
            carried=held,
            carried_free=carried_free,
            floor_z=self.workcell.floor_z - FLOOR_SLACK_M,
            counters=self.stats.counters,
            phase=phase,
            margin_m=COARSE_MARGIN_M if coarse else 0.0,
            validity=self.config.validity,
        )

    def joint_path(
        self,
        scene: ArmScene,
        coarse: ArmScene,
        arm: str,
        q_start: NDArray[np.float64],
        q_goal: NDArray[np.float64],
        key: Sequence[str],
        extra_radius_m: float = 0.0,
    ) -> MotionResult:
        """A free joint path (direct or RRT-Connect), seeded from the plan seed and ``key``.

        Searched first in the ``coarse`` scene at a coarse step, then verified in
        ``scene`` at the fine step; when that fails, searched in ``scene`` with
        ``RETRY_FACTOR`` times the budget."""
        fine_res = self.resolution_rad(arm, extra_radius_m)
        seed = seed_for(self.config.seed, *key)
        limits = (self.model.lower_rad, self.model.upper_rad)
        if coarse(q_start) and coarse(q_goal):
            result = plan_joint_path(
                coarse, q_start, q_goal, *limits,
                resolution_rad=fine_res * 2.0 * COARSE_MARGIN_M / self.step_m,
                time_s=self.config.rrt_time_s, seed=seed,
            )  # fmt: skip
            verified = result.q is not None and all(
                segment_free(scene, a, b, fine_res)[0]
                for a, b in zip(result.q[:-1], result.q[1:], strict=True)
            )
            if verified:
                self._count(result)
                return result
        # Not found with margins (or not free without them): a narrow passage, searched
        # without margins and with a larger budget.
        result = plan_joint_path(
            scene, q_start, q_goal, *limits, resolution_rad=fine_res,
            time_s=RETRY_FACTOR * self.config.rrt_time_s, seed=seed,
        )  # fmt: skip
        self._count(result)
        return result

    def _count(self, result: MotionResult) -> None:
        if result.rrt:
            self.stats.rrt_queries += 1
            if not result.found:
                self.stats.rrt_failures += 1
        elif result.found:
            self.stats.direct_paths += 1
