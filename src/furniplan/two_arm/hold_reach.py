"""Which arm, with which tool, can hold each part home in the finished assembly: a
grasp on the part where every other part is placed, that the arm reaches at the
part's final pose free of the floor, itself and the parts. The last steps are where
a holder has least room, so ``--tool auto`` ranks pairs of tools by these holds,
after the parts either arm places (``tool_choice.py``). A ranking only: the planner
checks every hold it takes."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from furniplan import phase_clock
from furniplan.config import PlanConfig
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.grasps.grasp_options import GraspOptions
from furniplan.grasps.tool_grasps import friction_of, tool_grasps
from furniplan.robot.tool import ParallelJawTool, Tool
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.graspable import workcell_for
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.regrasp import spread_points
from furniplan.two_arm.scene import Layout

_POINTS_PER_FACE = 3
_GRASPS_TRIED = 30


def hold_reach(
    assembly: Assembly,
    contacts: ContactGraph,
    sequence: DisassemblyPlan,
    tools: Sequence[Tool],
    config: PlanConfig,
    workcell: Workcell | None = None,
) -> Mapping[tuple[str, str, str], bool]:
    """(tool spec, arm, part) → whether that arm, carrying that tool, can hold the part
    home with the rest of the assembly placed (``assembly`` and ``contacts`` in the
    frame of ``sequence``), in ``workcell`` (default: the paper's)."""
    out: dict[tuple[str, str, str], bool] = {}
    for tool in tools:
        out.update(tool_holds(HoldScene(assembly, contacts, sequence, config, workcell), tool))
    return out


@dataclass(frozen=True)
class HoldScene:
    """Where the holds are worked out: ``assembly`` and ``contacts`` in the frame of
    ``sequence``, in ``workcell`` (None: the paper's)."""

    assembly: Assembly
    contacts: ContactGraph
    sequence: DisassemblyPlan
    config: PlanConfig
    workcell: Workcell | None = None


def tool_holds(scene: HoldScene, tool: Tool) -> dict[tuple[str, str, str], bool]:
    """``hold_reach`` for one tool, on every arm."""
    motion = _hold_motion(scene, tool)
    return {
        (tool.spec, arm, part): _holds(motion, tool, arm, part)
        for part in scene.assembly.names
        for arm in motion.problem.workcell.arm_names
    }


@phase_clock.timed("arms")  # the ranking of tools plans arm motions: arm planning
def _hold_motion(scene: HoldScene, tool: Tool) -> ArmMotion:
    """The motion service of ``scene`` with ``tool`` on every arm."""
    base = workcell_for(scene.config) if scene.workcell is None else scene.workcell
    cell = base.with_tools({a: tool for a in base.arm_names})
    return ArmMotion(
        Problem.build(scene.assembly, scene.contacts, scene.sequence, cell, scene.config)
    )


class LazyHolds(Mapping[tuple[str, str, str], bool]):
    """``hold_reach`` worked out a hold at a time, when first asked for: the ranking of
    pairs of tools needs a hold only while a pair with it could still rank first."""

    def __init__(self, scene: Callable[[], HoldScene], tools: Sequence[Tool], arms: Sequence[str]):
        self._scene = scene
        self._tools = {t.spec: t for t in tools}
        self._arms = tuple(arms)
        self._motions: dict[str, ArmMotion] = {}
        self._known: dict[tuple[str, str, str], bool] = {}

    def __getitem__(self, key: tuple[str, str, str]) -> bool:
        held = self._known.get(key)
        if held is None:
            spec, arm, part = key
            tool = self._tools[spec]  # KeyError for a tool not on offer
            motion = self._motions.get(spec)
            if motion is None:
                motion = self._motions[spec] = _hold_motion(self._scene(), tool)
            if arm not in self._arms or part not in motion.problem.assembly.names:
                raise KeyError(key)
            held = self._known[key] = _holds(motion, tool, arm, part)
        return held

    def __iter__(self) -> Iterator[tuple[str, str, str]]:
        parts = self._scene().assembly.names
        return ((s, a, p) for s in self._tools for p in parts for a in self._arms)

    def __len__(self) -> int:
        return len(self._tools) * len(self._arms) * len(self._scene().assembly.names)

    def known(self, key: tuple[str, str, str]) -> bool | None:
        """The hold if worked out, else None (without working it out)."""
        return self._known.get(key)


@phase_clock.timed("arms")
def _holds(motion: ArmMotion, tool: Tool, arm: str, part: str) -> bool:
    """Whether ``arm`` reaches some grasp of ``part`` home, everything placed."""
    problem = motion.problem
    homes = {n: problem.final_pose(n) for n in problem.order}
    present = tuple(n for n in problem.order if n != part)
    options = GraspOptions(seed=problem.config.seed, friction=friction_of(problem.config))
    found = tool_grasps(tool, problem.assembly.part(part), problem.assembly, present, options)
    if isinstance(tool, ParallelJawTool):
        grasps = [c.grasp for c in found]
    else:  # a few cup points spread over each face, faces in turn
        faces = list(spread_points(found, _POINTS_PER_FACE).values())
        grasps = [c.grasp for k in range(_POINTS_PER_FACE) for pts in faces if k < len(pts)
                  for c in pts[k]]  # fmt: skip
    kin = problem.kin[arm]
    for g in grasps[:_GRASPS_TRIED]:
        motion.set_grip(arm, g.width_m)
        scene = motion.scene(arm, Layout(None, homes, touching=(part,)), "hold_reach")
        if any(scene(sol.q) for sol in kin.ik(homes[part] @ g.T_part_tcp)):
            return True
    return False
