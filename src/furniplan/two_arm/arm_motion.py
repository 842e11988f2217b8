"""``ArmMotion``: the motion service of one two-arm plan. It holds each arm's
collision model as its tool is now (the jaws' width on the part they hold), makes
the validity scenes (fast or exact, as the plan's ``validity`` says) and plans the
joint paths between two configurations; and it counts the work done."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.grasps.jaws.search import WORK as JAW_WORK
from furniplan.motion.joint_path import JointSearch, plan_joint_path, segment_free
from furniplan.motion.ompl_query import seed_for
from furniplan.motion.result import MotionResult
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.tool import ParallelJawTool
from furniplan.two_arm.part_shapes import PartShape
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.scene import ArmScene, CheckSettings, Counters, Layout

FLOOR_SLACK_M = 1.0e-4
"""A carried part may reach this far below the floor (a staged part lies on it)."""

RETRY_FACTOR = 3.0
"""The fine search, after the coarse one failed, has this many times the budget."""

COARSE_MARGIN_M = 0.015
"""Joint paths are first searched with every clearance grown by this margin and checked
twice as coarsely (a point moving 2 * margin between checks stays within the margin of
one of them); the result is then verified at the fine step without margin."""


JAW_FRAME_CHECKS = 10
"""A grasp frame the jaw search tries costs about as much time as this many validity
checks (its pads' rays and the tool's boxes against the part and its neighbours)."""


@dataclass(eq=False)
class PlanStats:
    """Counters and times per phase of one plan."""

    counters: Counters = field(default_factory=Counters)
    rrt_queries: int = 0
    direct_paths: int = 0
    rrt_failures: int = 0
    restarts: int = 0
    regrasps: int = 0
    holds_taken: int = 0
    time_s: dict[str, float] = field(default_factory=dict)
    jaw_tested_at: int = field(default_factory=lambda: JAW_WORK.tested)

    def work(self) -> int:
        """The work done, in validity checks: those made, and the grasp frames the jaw
        search tried meanwhile (``JAW_FRAME_CHECKS`` each)."""
        return self.counters.checks + JAW_FRAME_CHECKS * (JAW_WORK.tested - self.jaw_tested_at)

    @contextmanager
    def timed(self, phase: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.time_s[phase] = self.time_s.get(phase, 0.0) + time.perf_counter() - t0


@dataclass(frozen=True, eq=False)
class Scenes:
    """One layout's validity tests for a joint search: ``fine``, as certified, and
    ``coarse``, every clearance grown by ``COARSE_MARGIN_M`` (the first pass); ``arm``
    the moving arm's name."""

    arm: str
    fine: ArmScene
    coarse: ArmScene


class ArmMotion:
    """Scenes and joint paths of one plan (stateful: each arm's tool as it is now, and
    the counters of work done)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        wc = problem.workcell
        self.stats = PlanStats()
        self.grips: dict[str, float] = {a: 0.0 for a in wc.arm_names}
        self._models: dict[tuple[str, float], tuple[ArmCollisionModel, ...]] = {
            (a, 0.0): (wc.collision_model(a), wc.collision_model(a, margin_m=COARSE_MARGIN_M))
            for a in wc.arm_names
        }
        self.arms: dict[str, ArmCollisionModel] = {
            a: self._models[(a, 0.0)][0] for a in wc.arm_names
        }
        self.coarse_arms = {a: self._models[(a, 0.0)][1] for a in wc.arm_names}
        # The racks' walls of the attempt under way, checked like staged parts.
        self.fixtures: dict[str, PartShape] = {}

    def arm_model(self, arm: str, grip_m: float, coarse: bool = False) -> ArmCollisionModel:
        """Arm ``arm``'s collision model with its tool holding a part ``grip_m`` wide
        (parallel jaws: each finger over its travel from open to closed on the part)."""
        key = (arm, round(float(grip_m), 4))
        models = self._models.get(key)
        if models is None:
            wc = self.problem.workcell
            tool = wc.tool_for_grip(arm, grip_m)
            models = self._models[key] = (
                wc.collision_model(arm, tool=tool),
                wc.collision_model(arm, margin_m=COARSE_MARGIN_M, tool=tool),
            )
        return models[1 if coarse else 0]

    def open_arm_model(self, arm: str, grip_m: float, coarse: bool = False) -> ArmCollisionModel:
        """Arm ``arm``'s collision model with its jaws open around a part ``grip_m``
        wide, as they come to it or leave it (every finger shape at the opening)."""
        key = (arm, -round(float(grip_m), 4))  # apart from the travel models of the same width
        models = self._models.get(key)
        if models is None:
            wc = self.problem.workcell
            tool = wc.tool_of(arm)
            assert isinstance(tool, ParallelJawTool)
            tool = tool.with_opening(tool.approach_width_m(grip_m))
            models = self._models[key] = (
                wc.collision_model(arm, tool=tool),
                wc.collision_model(arm, margin_m=COARSE_MARGIN_M, tool=tool),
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

    def resolution_rad(self, arm: str, extra_radius_m: float = 0.0) -> float:
        """Euclidean joint step with no arm point (nor carried-part point within
        ``extra_radius_m`` of the TCP) moving more than ``step_m``: the displacement
        bound is sum_i |dq_i| R_i <= |dq| |R| (Cauchy-Schwarz)."""
        coll = self.arms[arm]
        radii = np.array(
            [coll.max_displacement(np.zeros(6), np.eye(6)[i], extra_radius_m) for i in range(6)]
        )
        return self.problem.step_m / float(np.linalg.norm(radii))

    def scene(self, arm: str, layout: Layout, phase: str, coarse: bool = False) -> ArmScene:
        """The validity test of ``arm`` in ``layout`` (``coarse``: every clearance grown
        by ``COARSE_MARGIN_M``)."""
        problem = self.problem
        arms = self.coarse_arms if coarse else self.arms
        moving = arms[arm]
        if layout.touching and isinstance(problem.workcell.tool_of(arm), ParallelJawTool):
            # Jaws come to a part, or leave it, open around it: every shape of the tool,
            # the pads too, must clear it (a cup only touches its face).
            moving = self.open_arm_model(arm, self.grips[arm], coarse)
            layout = Layout(layout.q_other, layout.parts, (), layout.held)
        settings = CheckSettings(
            counters=self.stats.counters,
            phase=phase,
            floor_z=problem.workcell.floor_z - FLOOR_SLACK_M,
            margin_m=COARSE_MARGIN_M if coarse else 0.0,
            validity=problem.config.validity,
        )
        other = None if layout.q_other is None else arms[problem.other(arm)]
        shapes = {**problem.shapes, **self.fixtures} if self.fixtures else problem.shapes
        return ArmScene(moving, other, shapes, layout, settings)

    def scenes(self, arm: str, layout: Layout, phase: str) -> Scenes:
        """The fine and coarse tests of ``arm`` in ``layout``, for a joint search."""
        return Scenes(arm, self.scene(arm, layout, phase), self.scene(arm, layout, phase, True))

    def joint_path(
        self,
        scenes: Scenes,
        q_start: NDArray[np.float64],
        q_goal: NDArray[np.float64],
        key: tuple[str, ...],
        extra_radius_m: float = 0.0,
    ) -> MotionResult:
        """A free joint path (direct or RRT-Connect), seeded from the plan seed and ``key``.

        Searched first in the coarse scene at a coarse step, then verified in the fine
        one at the fine step; when that fails, searched in the fine scene with
        ``RETRY_FACTOR`` times the budget. ``extra_radius_m``: how far the carried
        part reaches from the TCP."""
        problem = self.problem
        fine_res = self.resolution_rad(scenes.arm, extra_radius_m)
        seed = seed_for(problem.config.seed, *key)
        model = problem.workcell.model_of(scenes.arm)
        limits = (model.lower_rad, model.upper_rad)
        rrt_s = problem.config.rrt_time_s
        coarse, fine = scenes.coarse, scenes.fine
        if coarse(q_start) and coarse(q_goal):
            result = plan_joint_path(
                coarse, q_start, q_goal, limits,
                JointSearch(fine_res * 2.0 * COARSE_MARGIN_M / problem.step_m, rrt_s, seed),
            )  # fmt: skip
            verified = result.q is not None and all(
                segment_free(fine, a, b, fine_res)[0]
                for a, b in zip(result.q[:-1], result.q[1:], strict=True)
            )
            if verified:
                self._count(result)
                return result
        # Not found with margins (or not free without them): a narrow passage, searched
        # without margins and with a larger budget.
        result = plan_joint_path(
            fine, q_start, q_goal, limits, JointSearch(fine_res, RETRY_FACTOR * rrt_s, seed)
        )
        self._count(result)
        return result

    def _count(self, result: MotionResult) -> None:
        if result.rrt:
            self.stats.rrt_queries += 1
            if not result.found:
                self.stats.rrt_failures += 1
        elif result.found:
            self.stats.direct_paths += 1
