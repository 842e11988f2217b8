"""Gravity check: after each step, does the partial assembly stand?

The cell at the end of the step is rebuilt with gravity: arms frozen where they
are, each part held by suction welded to its tool, the parts placed so far as
free bodies (with ``fastened``, welded to the parts they touch in the finished
assembly, the paper's assumption). After a short window every part must still
be where it started. A state whose parts are all welded to tools (held, or
fastened to a held part) has nothing to decide, and is not simulated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import trimesh

from furniplan.sim.arms import URGeometry
from furniplan.sim.grip_checks import pose_error
from furniplan.sim.mjcf import Frozen, PartBody, Weld, build_scene
from furniplan.sim.replay import StepState
from furniplan.sim.report import Drift


@dataclass(frozen=True)
class StabilityCheck:
    """What the gravity check welds and allows.

    touching: pairs of part names in contact in the finished assembly, welded
        together when ``fastened``, or in the states from step ``fastened_from`` on.
    window_s: how long each state is watched; position_tol_m, rotation_tol_deg: how
        far a part may drift meanwhile.
    """

    touching: frozenset[tuple[str, str]]
    fastened: bool = False
    fastened_from: int | None = None
    window_s: float = 0.5
    position_tol_m: float = 5e-3
    rotation_tol_deg: float = 2.0


def check_stability(
    step_states: tuple[StepState, ...],
    T_world_base: dict,
    geometry: URGeometry,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    check: StabilityCheck,
    jaw_width: Callable[[str, float], float] | None = None,
) -> tuple[Drift, ...]:
    """Parts that move more than ``check``'s tolerances in the window after each step.

    jaw_width: (arm, time) → the pads apart of an arm's parallel jaws while it holds a
        part (``Timeline.jaw_width``); an idle arm's jaws stand open.
    """
    touching, fastened, fastened_from = check.touching, check.fastened, check.fastened_from
    drifts: list[Drift] = []
    for state in step_states:
        names = sorted(state.part_poses)
        if not names:
            continue
        welds = [Weld(("part", p), ("tool", arm)) for p, arm in state.held.items() if p in names]
        if fastened or (fastened_from is not None and state.step >= fastened_from):
            welds += [
                Weld(("part", a), ("part", b))
                for a in names
                for b in names
                if a < b and ((a, b) in touching or (b, a) in touching)
            ]
        if all_on_tools(names, welds):
            continue  # nothing free to fall: the window would measure only the welds' give
        # The tools on the arms at the step's end (a plan with tool changes).
        here = geometry.with_tools(dict(state.tools)) if state.tools else geometry
        scene = build_scene(
            T_world_base,
            here,
            [PartBody(n, pieces[n], state.part_poses[n]) for n in names],
            Frozen(state.q, tuple(welds), _jaw_widths(state, here, jaw_width)),
        )
        m, d = scene.model, scene.data
        mujoco.mj_forward(m, d)
        start = {n: scene.part_pose(n) for n in names}
        worst = {n: (0.0, 0.0) for n in names}
        for _ in range(int(round(check.window_s / m.opt.timestep))):
            mujoco.mj_step(m, d)
            for n in names:
                dp, dr = pose_error(scene.part_pose(n), start[n])
                worst[n] = (max(worst[n][0], dp), max(worst[n][1], dr))
        for n in names:
            dp, dr = worst[n]
            if dp > check.position_tol_m * 1e3 or dr > check.rotation_tol_deg:
                drifts.append(Drift(state.step, n, dp, dr))
    return tuple(drifts)


def all_on_tools(names: list[str], welds: list[Weld]) -> bool:
    """Whether every part is welded to a tool on a frozen arm, directly or through the
    parts it is welded to."""
    held = {w.a[1] for w in welds if w.b[0] == "tool"}  # a part's weld to its tool
    links = [(w.a[1], w.b[1]) for w in welds if w.a[0] == w.b[0] == "part"]
    grew = True
    while grew:
        grew = False
        for a, b in links:
            if (a in held) != (b in held):
                held |= {a, b}
                grew = True
    return all(n in held for n in names)


def _jaw_widths(
    state: StepState, geometry: URGeometry, jaw_width: Callable[[str, float], float] | None
) -> dict[str, float]:
    """Arm → pads apart: closed on the part it holds, else fully open."""
    out = {}
    for arm, rec in geometry.arm_tools.items():
        if rec.get("kind") == "parallel":
            out[arm] = float(rec["stroke_m"])  # type: ignore[arg-type]
    for arm in state.held.values():
        if arm in out and jaw_width is not None:
            out[arm] = jaw_width(arm, state.time_s)
    return out
