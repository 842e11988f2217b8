"""Whether each vacuum cup of a plan made with a vacuum (plan.json ``vacuum_kpa``)
holds the part it carries, everywhere the plan carries it.

The holding model is the one docs/usage.md states (``--vacuum``), written here
again from that statement: the cup pulls F = vacuum × π r²; the load is the force f
and the moment τ = c × f (c: the part's centre of mass from the cup's centre) the
cup exerts on the part, with f the part's mass times its acceleration plus its
weight, and at an insertion's end the push of 20 N along its last motion; it holds
while 1.5 (t + s/0.5 + p/r + q/(0.5 · 2r/3)) ≤ F, where t is f's pull along the
cup's axis, s its shear, p the moment tilting the cup and q the one about its axis.
The part's acceleration comes from its centre of mass at the plan's own samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import Arm
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan, Segment

SAFETY, MU, PUSH_N, G = 1.5, 0.5, 20.0, 9.81
CARRIED = ("lift", "carry", "insert")


def cup_problems(plan: Plan, assembly: Assembly, arm_at: Callable[[str, float], Arm]) -> list[str]:
    """A line per carried segment where the cup would let go (none without a vacuum);
    ``arm_at(arm, t)``: the arm with the tool it carries at time t."""
    if plan.vacuum_kpa is None:
        return []
    out = []
    for step in plan.steps:
        carried = [s for s in step.segments if s.arm == step.arm and s.kind in CARRIED]
        t = carried[0].start_s if carried else step.start_s
        record: dict = plan.tool_at(step.arm, t)
        if record.get("kind", "suction") != "suction":
            continue
        r = 0.5 * float(record.get("cup_diameter_m", plan.cup_diameter_m))
        pull = plan.vacuum_kpa * 1e3 * math.pi * r * r
        mass = assembly.part(step.part).volume_m3 * plan.density_kg_m3
        T_tcp_part = np.asarray(np.linalg.inv(step.grasp.T_part_tcp), dtype=np.float64)
        for seg in step.segments:
            if seg.arm != step.arm or seg.part != step.part or seg.kind not in CARRIED:
                continue
            need = _needs(arm_at(step.arm, t), seg, mass, T_tcp_part[:3, 3], r)
            k = int(np.argmax(need))
            if need[k] > pull:
                out.append(
                    f"step {step.index}: arm {step.arm}'s cup would let {step.part!r} go in "
                    f"its {seg.kind} at {seg.times[k]:.2f} s: it needs {need[k]:.0f} N, the "
                    f"vacuum of {plan.vacuum_kpa:g} kPa pulls {pull:.0f} N"
                )
    return out


def _needs(
    arm: Arm, seg: Segment, mass: float, com_tcp: NDArray[np.float64], r: float
) -> NDArray[np.float64]:
    """(k,) the pull each sample of ``seg`` needs, with the safety factor."""
    F = arm.frames_many(np.asarray(seg.q, dtype=float))[:, 6] @ arm.T_flange_tcp
    R, com = F[:, :3, :3], F[:, :3, :3] @ com_tcp + F[:, :3, 3]
    t = np.asarray(seg.times, dtype=float)
    accel = np.zeros_like(com)
    if len(t) >= 3:
        accel = np.gradient(np.gradient(com, t, axis=0), t, axis=0)
    f = mass * (accel + np.array([0.0, 0.0, G]))
    if seg.kind == "insert" and len(com) >= 2:
        last = com[-1] - com[-2]
        f[-1] += PUSH_N * last / max(float(np.linalg.norm(last)), 1e-12)
    f_tcp = np.einsum("kji,kj->ki", R, f)  # Rᵀ f, each sample
    tau = np.cross(com_tcp, f_tcp)
    load = (
        np.maximum(0.0, -f_tcp[:, 2])
        + np.hypot(f_tcp[:, 0], f_tcp[:, 1]) / MU
        + np.hypot(tau[:, 0], tau[:, 1]) / r
        + np.abs(tau[:, 2]) / (MU * 2.0 * r / 3.0)
    )
    return np.asarray(SAFETY * load)
