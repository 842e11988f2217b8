"""A carried segment slowed until its vacuum cup holds the part all along it.

Moving, the cup's load is the load at rest (the weight, an insertion's push) plus
what the part's acceleration adds (``grasps.suction.hold``). Timing the same path
k times slower divides every acceleration by k², and the load is convex in the
force, so at each sample load(k) ≤ rest + (moving − rest) / k². The slowest
sample's k² = (moving − rest) / (1 − rest) brings every sample within the cup's
pull; a path whose load at rest does not fit is the planner's to refuse
(``cup_hold.py``), not the timing's.
"""

from __future__ import annotations

import math

from furniplan.geometry.poses import invert
from furniplan.grasps.grasp import Grasp
from furniplan.grasps.suction.hold import CarriedPart, path_loads
from furniplan.motion.timing import TimedPath
from furniplan.robot.tool import VacuumTool
from furniplan.two_arm.cup_hold import vacuum_hold
from furniplan.two_arm.payload import part_mass_kg
from furniplan.two_arm.problem import Problem


def cup_paced(
    problem: Problem, arm: str, carried: tuple[str, Grasp], timed: TimedPath, push_n: float
) -> TimedPath:
    """``timed``, slowed just enough that ``arm``'s cup holds the part it carries
    (``carried``: its name and grasp) at every sample; ``timed`` itself for jaws, without
    a vacuum (``--vacuum``) or when it already holds. ``push_n``: the push at its end."""
    tool, hold = problem.workcell.tool_of(arm), vacuum_hold(problem)
    if not isinstance(tool, VacuumTool) or hold is None or len(timed.times) < 3:
        return timed
    name, grasp = carried
    part = CarriedPart(part_mass_kg(problem.assembly.part(name), problem.config),
                       invert(grasp.T_part_tcp)[:3, 3])  # fmt: skip
    rest, moving = path_loads(problem.kin[arm], tool, hold, part, (timed.times, timed.q), push_n)
    slower = 1.0
    for r, m in zip(rest.ratio.tolist(), moving.ratio.tolist(), strict=True):
        if m > 1.0 and r < 1.0:
            slower = max(slower, math.sqrt((m - r) / (1.0 - r)))
    if slower == 1.0:
        return timed
    return TimedPath(timed.times * slower * (1.0 + 1e-6), timed.q)
