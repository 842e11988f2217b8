"""The MuJoCo confirmation of a statics verdict: does the stage really stay put?

The same question as ``furniplan.statics.check_stage``, asked of the simulator: the parts
present at their poses, gravity, the floor, the plan's friction; the fixed parts welded in
place (a gripper holding them where they are); the loads as external forces at their
points, moving with their parts, ramped up over the first fifth of the window (an arm
pressing a part home) and then held. Every point of every part must stay within
``Tolerances.placement_m`` of where it started, throughout the window.

Each part weighs what the statics says (volume × density), at its volume centroid; its
pieces give the shape of its inertia. The scene is ``sim.mjcf``'s, with stiffer contacts
(``CONTACT_TIME_CONSTANT_S``) and without arms.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.config import PlanConfig
from furniplan.sim.push_scene import compile_stage, simulation_pieces
from furniplan.statics import Stage, StaticModel

RAMP_SHARE = 0.2  # of the window, over which the loads grow to their full size


@dataclass(frozen=True)
class PartMotion:
    """How far one part moved in the window: the most over the window, not at its end.

    position_m: its volume centroid's displacement, metres.
    rotation_rad: its rotation, radians.
    point_m: the displacement of its farthest-moving point, metres (what is compared).
    """

    part: str
    position_m: float
    rotation_rad: float
    point_m: float


@dataclass(frozen=True)
class PushCheck:
    """The simulator's answer for a stage.

    motions: one per part present, in sorted order (a fixed part moves 0).
    tolerance_m: the most any point may move (``Tolerances.placement_m``).
    window_s: how long the stage was simulated, seconds.
    not_colliding: pairs of parts that do not collide in the simulation: joints of the
        model, and pairs whose pieces overlap at the start (``sim.push_scene``).
    """

    motions: tuple[PartMotion, ...]
    tolerance_m: float
    window_s: float
    not_colliding: tuple[tuple[str, str], ...] = ()

    @property
    def stays(self) -> bool:
        """Whether every point of every part stayed within the tolerance."""
        return all(m.point_m <= self.tolerance_m for m in self.motions)

    @property
    def worst(self) -> PartMotion | None:
        """The part whose point moved farthest (None when no part is present)."""
        return max(self.motions, key=lambda m: m.point_m, default=None)


def push_check(
    model: StaticModel,
    stage: Stage,
    config: PlanConfig = PlanConfig(),  # noqa: B008 - frozen, safe as a default
    pieces: Mapping[str, tuple[trimesh.Trimesh, ...]] | None = None,
    window_s: float = 0.5,
) -> PushCheck:
    """Simulate ``stage`` for ``window_s`` seconds and measure how far each part moves.

    pieces: part name → convex pieces in the part frame; ``simulation_pieces`` of the
        parts present when not given (the same for every stage of an assembly: make them
        once, for all its parts, and pass them).
    """
    stage = stage.checked(model)
    names = sorted(stage.present)
    if pieces is None:
        pieces = simulation_pieces(model, names, config.tolerances.placement_m)
    scene = compile_stage(model, stage, config, pieces)
    mj_model, bodies = scene.model, scene.bodies
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    start = {n: _pose(data, bodies[n]) for n in names}
    hulls = {n: np.asarray(model.assembly.part(n).mesh.convex_hull.vertices) for n in names}
    loads = [ld for ld in stage.loads if ld.part not in stage.fixed]
    anchors = [(bodies[ld.part], _in_body(start[ld.part], ld.point_m)) for ld in loads]
    worst = np.zeros((len(names), 3))
    steps = int(round(window_s / mj_model.opt.timestep))
    for k in range(steps):
        ramp = min(1.0, (k + 1) / max(1.0, RAMP_SHARE * steps))
        data.xfrc_applied[:] = 0.0
        for load, (body, anchor) in zip(loads, anchors, strict=True):
            point = data.xmat[body].reshape(3, 3) @ anchor + data.xpos[body]
            force = ramp * load.force_n
            data.xfrc_applied[body, :3] += force
            data.xfrc_applied[body, 3:] += np.cross(point - data.xipos[body], force)
        mujoco.mj_step(mj_model, data)
        for i, n in enumerate(names):
            worst[i] = np.maximum(worst[i], _moved(start[n], _pose(data, bodies[n]), hulls[n]))
    motions = tuple(PartMotion(n, *map(float, w)) for n, w in zip(names, worst, strict=True))
    return PushCheck(motions, config.tolerances.placement_m, window_s, scene.not_colliding)


def _pose(data: mujoco.MjData, body: int) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = data.xmat[body].reshape(3, 3)
    T[:3, 3] = data.xpos[body]
    return T


def _in_body(T_world_body: NDArray[np.float64], point: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) a world point in the body's frame."""
    return T_world_body[:3, :3].T @ (np.asarray(point, dtype=float) - T_world_body[:3, 3])


def _moved(
    T0: NDArray[np.float64], T1: NDArray[np.float64], hull: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(3,) how far a body moved from T0 to T1: its origin (m), its rotation (rad) and its
    farthest point (m), over the (n, 3) hull vertices of its shape in its own frame (a rigid
    motion moves no point of a convex set farther than its farthest corner)."""
    dR = T1[:3, :3] - T0[:3, :3]
    dp = T1[:3, 3] - T0[:3, 3]
    cos = (np.trace(T0[:3, :3].T @ T1[:3, :3]) - 1.0) / 2.0
    points = float(np.linalg.norm(hull @ dR.T + dp, axis=1).max())
    return np.array([float(np.linalg.norm(dp)), float(np.arccos(np.clip(cos, -1.0, 1.0))), points])
