"""The assembly as a plan has it: rotated when the plan chose another resting pose."""

from __future__ import annotations

import numpy as np

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.rotate import rotate_assembly
from furniplan.plan import Plan


def assembly_in_plan_frame(assembly: Assembly, plan: Plan) -> Assembly:
    """``assembly`` moved into the plan's world (``T_world_assembly``), when it is not there.

    Part meshes and final poses then agree with the finishing paths and grasps.
    """
    seq = plan.disassembly
    if seq is None or not seq.removal_order:
        return assembly
    name = seq.removal_order[0]
    if np.allclose(seq.path(name).poses[0], assembly.part(name).T_world_part, atol=1e-6):
        return assembly
    return rotate_assembly(assembly, seq.T_world_assembly)


def final_pose(assembly: Assembly, plan: Plan, name: str) -> np.ndarray:
    """(4, 4) the part's assembled pose in the plan's world frame."""
    seq = plan.disassembly
    if seq is not None and name in seq.removal_order:
        return np.asarray(seq.path(name).poses[0], dtype=float)
    return assembly.part(name).T_world_part
