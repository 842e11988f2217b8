"""The assembly as a plan has it: moved by the plan's recorded ``T_world_assembly``."""

from __future__ import annotations

import numpy as np

from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan


def assembly_in_plan_frame(assembly: Assembly, plan: Plan) -> Assembly:
    """``assembly`` as loaded (as given to the planner), moved into the plan's world.

    Part poses then agree with the finishing paths and grasps.
    """
    seq = plan.disassembly
    return assembly if seq is None else assembly.transformed(seq.T_world_assembly)


def final_pose(assembly: Assembly, plan: Plan, name: str) -> np.ndarray:
    """(4, 4) the part's assembled pose in the plan's world frame (``assembly`` in
    that frame, for a part the plan has no path of)."""
    seq = plan.disassembly
    if seq is not None and name in seq.removal_order:
        return np.asarray(seq.final_pose(name), dtype=float)
    return assembly.part(name).T_world_part
