"""The simulator's confirmation of the steps a plan leaves to statics: does each partial
assembly the plan says stays put (unheld, or held without fastening) stay put in MuJoCo,
under gravity and the step's insertion push (``sim.push_check``)?"""

from __future__ import annotations

from collections.abc import Mapping

import trimesh

from furniplan.config import PlanConfig
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan
from furniplan.sim.push_check import push_check
from furniplan.sim.push_scene import simulation_pieces
from furniplan.statics import Stage, StaticModel, static_model
from furniplan.two_arm.steadiness import SimulateStage, simulated_moves


def stage_simulation(config: PlanConfig) -> SimulateStage:
    """A ``SimulateStage`` at ``config``'s friction and tolerance; each assembly's
    pieces are made once, for all its parts, and kept for its later stages."""
    made: dict[int, tuple[StaticModel, Mapping[str, tuple[trimesh.Trimesh, ...]]]] = {}

    def simulate(model: StaticModel, stage: Stage) -> str:
        known = made.get(id(model))
        if known is None or known[0] is not model:
            names = [p.name for p in model.assembly.parts]
            known = made[id(model)] = (model, simulation_pieces(model, names, _tol(config)))
        check = push_check(model, stage, config, known[1])
        worst = check.worst
        if check.stays or worst is None:
            return ""
        return (f"part {worst.part!r} moves {worst.point_m * 1e3:.1f} mm (more than "
                f"{_tol(config) * 1e3:g} mm) in {check.window_s:g} s")  # fmt: skip

    return simulate


def _tol(config: PlanConfig) -> float:
    return config.tolerances.placement_m


def unsteady_steps(plan: Plan, assembly: Assembly, config: PlanConfig) -> list[str]:
    """What ``validate --physics`` reports of the steps the plan leaves to statics:
    one line per such step whose parts move in the simulator (``assembly`` in the
    plan's world)."""
    model = static_model(assembly, config)
    moves = simulated_moves(model, plan, config.insert_push_n, stage_simulation(config))
    return [
        f"step {st.index + 1} ({st.part!r}, "
        + (f"held by arm {st.hold_arm} at {st.held_part!r}" if st.hold_arm else "unheld")
        + f"): {moved}"
        for st, moved in moves
    ]
