"""The simulator's scene of one stage, for the push check (``sim.push_check``).

``sim.mjcf``'s scene without arms, with the parts present as free bodies except the fixed
ones (welded in place: their free joints removed), and contacts stiffer than its default
(``CONTACT_TIME_CONSTANT_S``), so parts sink microns under their weight, not tenths of a
millimetre.

Parts collide by convex pieces (``sim.convex``). A part whose hulls sink into another
part at the final poses (a side's groove filled by its hull, where a back panel sits) is
cut exactly, grooves included. Two pairs do not collide: parts that overlap in the model,
which the simulator would push apart (the joint the overlap stands for is not modelled, so
the confirmation is stricter than the statics there), and parts whose pieces still sink
into each other (a bent rod's hull through a ring's): their pieces are not the parts.
CoACD's closer pieces (``sim.convex.approximate_pieces``) may be passed in for those;
they take minutes on a busy machine, so they are not made here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import trimesh

from furniplan.config import PlanConfig
from furniplan.sim.arms import ur_geometry
from furniplan.sim.convex import convex_pieces
from furniplan.sim.mjcf import Frozen, PartBody, SceneOptions, build_scene
from furniplan.statics import Stage, StaticModel

# MuJoCo's contact stiffness as a time constant: twice the scene's 2 ms time step, the
# stiffest it integrates stably (its default, 20 ms, lets a part sink and creep visibly).
CONTACT_TIME_CONSTANT_S = 0.004


@dataclass(frozen=True, eq=False)
class StageScene:
    """A compiled stage: ``model``, each part's body id (``bodies``), and the pairs of
    parts that do not collide in it (``not_colliding``, sorted names)."""

    model: mujoco.MjModel
    bodies: dict[str, int]
    not_colliding: tuple[tuple[str, str], ...]


def simulation_pieces(
    model: StaticModel, names: list[str], depth_m: float
) -> dict[str, tuple[trimesh.Trimesh, ...]]:
    """The convex pieces (part frame) each named part collides by: as ``sim.convex`` cuts
    them, or cut exactly where its hulls sink more than ``depth_m`` into another named
    part at the final poses (pairs that overlap in the model aside)."""
    pieces = {n: convex_pieces(model.assembly.part(n).mesh) for n in names}
    shapes = {n: c.pieces for n, c in pieces.items()}
    for a, b in _sunk(model, names, shapes, depth_m):
        for n in (a, b):
            if not pieces[n].exact:
                shapes[n] = convex_pieces(model.assembly.part(n).mesh, 1.0).pieces
    return shapes


def compile_stage(
    model: StaticModel,
    stage: Stage,
    config: PlanConfig,
    pieces: Mapping[str, tuple[trimesh.Trimesh, ...]],
) -> StageScene:
    """The stage's scene (see the module docstring), compiled, masses as the statics's."""
    names = sorted(stage.present)
    joints = {(min(p.a, p.b), max(p.a, p.b)) for p in model.patches_among(stage.present)
              if p.bilateral and p.a is not None}  # fmt: skip
    apart = sorted(joints | _sunk(model, names, pieces, config.tolerances.placement_m))
    parts = [PartBody(n, pieces[n], model.assembly.part(n).T_world_part) for n in names]
    # No arm is built: the scene takes an arm geometry all the same.
    scene = build_scene(
        {}, ur_geometry("ur5"), parts, Frozen({}), SceneOptions(friction=config.friction)
    )
    spec = mujoco.MjSpec.from_string(scene.xml)
    for geom in spec.geoms:
        geom.solref = [CONTACT_TIME_CONSTANT_S, 1.0]
    for k, name in enumerate(names):
        if name in stage.fixed:
            spec.delete(spec.joint(f"part{k}_free"))  # a body without a joint is welded
    for a, b in apart:
        spec.add_exclude(bodyname1=f"part{names.index(a)}", bodyname2=f"part{names.index(b)}")
    mj_model = spec.compile()
    bodies = {n: mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, f"part{k}")
              for k, n in enumerate(names)}  # fmt: skip
    for name, body in bodies.items():
        scale = model.mass_kg[name] / mj_model.body_mass[body]
        mj_model.body_mass[body] *= scale
        mj_model.body_inertia[body] *= scale
        mj_model.body_ipos[body] = 0.0  # the part frame's origin is its volume centroid
    mujoco.mj_setConst(mj_model, mujoco.MjData(mj_model))
    return StageScene(mj_model, bodies, tuple(apart))


def _sunk(
    model: StaticModel,
    names: list[str],
    pieces: Mapping[str, tuple[trimesh.Trimesh, ...]],
    depth_m: float,
) -> set[tuple[str, str]]:
    """The pairs of named parts whose pieces sink more than ``depth_m`` into each other at
    the final poses (sorted names), pairs that overlap in the model aside."""
    parts = [PartBody(n, pieces[n], model.assembly.part(n).T_world_part) for n in names]
    scene = build_scene({}, ur_geometry("ur5"), parts, Frozen({}))
    scene.kinematics()
    joints = {frozenset((p.a, p.b)) for p in model.patches if p.bilateral}
    sunk: set[tuple[str, str]] = set()
    for contact in scene.data.contact[: scene.data.ncon]:
        a, b = (scene.geom_entity[g].part for g in (contact.geom1, contact.geom2))
        if a is None or b is None or a == b or contact.dist >= -depth_m:
            continue
        if frozenset((a, b)) not in joints:
            sunk.add((min(a, b), max(a, b)))
    return sunk
