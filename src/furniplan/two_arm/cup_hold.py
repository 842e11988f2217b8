"""Whether an arm's vacuum cup holds its part where the plan carries it, at rest:
its weight at every orientation the arm turns it through, and at its final pose
the insertion push along its last motion (``grasps.suction.hold``). What the
motion's accelerations add is left to the timing, which slows a carried segment
until the whole load fits (``cup_timing.py``); that is only possible where the
load at rest already fits, which this module asks of every grasp and carry.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.poses import invert
from furniplan.grasps.grasp import Grasp
from furniplan.grasps.suction.hold import G_M_S2, CupLoad, SuctionHold, cup_load, hold_at
from furniplan.robot.tool import VacuumTool
from furniplan.two_arm.payload import part_mass_kg
from furniplan.two_arm.problem import Problem


def vacuum_hold(problem: Problem) -> SuctionHold | None:
    """The holding model at the plan's vacuum (``--vacuum``), None without one."""
    return hold_at(problem.config.vacuum_kpa)


def cups_limited(problem: Problem, arm: str) -> bool:
    """Whether ``arm`` carries with a cup whose pull the plan limits (``--vacuum``)."""
    tool = problem.workcell.tool_of(arm)
    return isinstance(tool, VacuumTool) and vacuum_hold(problem) is not None


def _at(
    problem: Problem,
    arm: str,
    name: str,
    grasp: Grasp,
    T_world_tcp: NDArray[np.float64],
    push_world: NDArray[np.float64] | None = None,
) -> CupLoad:
    """The load of ``arm``'s cup (``cups_limited``) holding part ``name`` still at
    ``T_world_tcp``."""
    tool, hold = problem.workcell.tool_of(arm), vacuum_hold(problem)
    assert isinstance(tool, VacuumTool) and hold is not None
    mass = part_mass_kg(problem.assembly.part(name), problem.config)
    force = np.array([0.0, 0.0, mass * G_M_S2])
    if push_world is not None:
        force = force + push_world
    com_tcp = invert(grasp.T_part_tcp)[:3, 3]  # the part frame's origin: its centroid
    return cup_load(tool, hold, T_world_tcp, com_tcp, force)


def final_load(problem: Problem, arm: str, name: str, grasp: Grasp) -> CupLoad | None:
    """The larger load at the part's final pose: coming home at rest (the weight alone,
    as along its finishing path), or pushed home along its last motion (None: not a
    cup, or no vacuum set)."""
    if not cups_limited(problem, arm):
        return None
    path = problem.sequence.finishing_path(name)
    last = path[-1][:3, 3] - path[-2][:3, 3] if len(path) >= 2 else np.zeros(3)
    push = problem.config.insert_push_n * last / max(float(np.linalg.norm(last)), 1e-12)
    T_tcp = path[-1] @ grasp.T_part_tcp
    return max((_at(problem, arm, name, grasp, T_tcp, p) for p in (None, push)),
               key=lambda x: x.ratio)  # fmt: skip


def worst_carried(
    problem: Problem, arm: str, name: str, grasp: Grasp, qs: Iterable[NDArray[np.float64]]
) -> CupLoad | None:
    """The largest load at rest at the joint configurations ``qs`` (None: not a cup,
    no vacuum set, or no configuration)."""
    if not cups_limited(problem, arm):
        return None
    poses = np.asarray(problem.kin[arm].tcp(np.asarray(list(qs), dtype=float)), dtype=float)
    loads = [_at(problem, arm, name, grasp, T) for T in poses.reshape(-1, 4, 4)]
    return max(loads, key=lambda x: x.ratio, default=None)


_SAMPLES_PER_EDGE = 8  # a cup's load at rest along each edge of a carried joint path


def carry_slips(
    problem: Problem, arm: str, part: str, grasp: Grasp, paths: Iterable[NDArray[np.float64]]
) -> str | None:
    """Why ``arm``'s cup would not hold ``part`` still along the joint ``paths`` it is
    carried on (each edge sampled), or None (also for jaws, or with no vacuum set)."""
    if not cups_limited(problem, arm):
        return None
    qs = [q for path in paths for q in _densified(path, _SAMPLES_PER_EDGE)]
    load = worst_carried(problem, arm, part, grasp, qs)
    if load is None or load.ratio <= 1.0:
        return None
    tool, hold = problem.workcell.tool_of(arm), vacuum_hold(problem)
    assert isinstance(tool, VacuumTool) and hold is not None
    return "carry: " + load.text(tool, hold, "holding the part at rest where it turns")


def _densified(path: NDArray[np.float64], per_edge: int) -> NDArray[np.float64]:
    """(k, 6) joint path ``path`` with ``per_edge`` points on each edge, its ends kept."""
    if len(path) < 2:
        return path
    t = np.linspace(0.0, 1.0, per_edge, endpoint=False)
    inner = path[:-1, None, :] + t[None, :, None] * np.diff(path, axis=0)[:, None, :]
    return np.vstack([inner.reshape(-1, path.shape[1]), path[-1:]])
