"""The fast validity layer against the exact one, on the real example meshes.

The property: over random scenes (parts placed, the other arm anywhere, a part
carried or not, a margin or none) and random configurations, many near the
parts, the fast layer gives the exact layer's verdict on every configuration
(it calls nothing free that the exact test finds in collision, and every
collision it reports was confirmed exactly), and a batch reports the first
configuration the exact test refuses. The bounds it rests on are checked
against coal and trimesh distances.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import coal
import numpy as np
import trimesh
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from furniplan.blueprint import load_assembly
from furniplan.motion import primitives as P
from furniplan.motion.convex_bound import convex_bound
from furniplan.robot import default_workcell, make_tool
from furniplan.two_arm import ArmScene, CheckSettings, Counters, Held, Layout
from furniplan.two_arm.part_shapes import part_shapes

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@cache
def _world(name: str, tool: str = "suction"):
    assembly = load_assembly(EXAMPLES / name, units="mm")
    # Parallel jaws add box primitives (palm, fingers, pads) to the arm.
    jaws = make_tool(tool).with_opening(0.05, 0.03)
    cell = default_workcell(tools={"A": jaws, "B": jaws})
    arms = {a: cell.collision_model(a) for a in cell.arm_names}
    coarse = {a: cell.collision_model(a, margin_m=0.015) for a in cell.arm_names}
    return assembly, cell, arms, coarse, part_shapes(assembly)


def _near_parts(rng, assembly, kin, n):
    """Configurations with the tool pointing down a few centimetres from a part."""
    out = []
    parts = assembly.parts
    for _ in range(8 * n):
        part = parts[rng.integers(len(parts))]
        spot = part.T_world_part[:3, :3] @ part.mesh.vertices[rng.integers(len(part.mesh.vertices))]
        # Tool pointing down, tilted up to about 60 degrees.
        tilt = Rotation.from_rotvec(np.r_[rng.normal(scale=0.6, size=2), rng.uniform(-3, 3)])
        T = np.eye(4)
        T[:3, :3] = tilt.as_matrix() @ np.diag([1.0, -1.0, -1.0])
        T[:3, 3] = spot + part.T_world_part[:3, 3] + rng.uniform([-0.1, -0.1, 0.0], 0.1)
        out += [s.q for s in kin.ik(T)[:2]]
        if len(out) >= n:
            break
    return out


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# The other arm's cup in this arm's pedestal: a collision of still shapes, the same
# at every configuration of this arm.
@example(seed=15574, name="table", tool="suction", carry=False, coarse=False)
@given(
    seed=st.integers(0, 2**31 - 1),
    name=st.sampled_from(["box", "table"]),
    tool=st.sampled_from(["suction", "2f85"]),
    carry=st.booleans(),
    coarse=st.booleans(),
)
def test_fast_validity_gives_the_exact_verdict(seed, name, tool, carry, coarse):
    assembly, cell, arms, coarse_arms, shapes = _world(name, tool)
    rng = np.random.default_rng(seed)
    models = coarse_arms if coarse else arms
    names = [p.name for p in assembly.parts]
    placed = {n: assembly.part(n).T_world_part for n in names if rng.uniform() < 0.7}
    touching = tuple(n for n in placed if rng.uniform() < 0.2)
    held = None
    if carry:
        name = names[rng.integers(len(names))]
        placed.pop(name, None)
        T_tcp_part = np.eye(4)
        T_tcp_part[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        T_tcp_part[:3, 3] = rng.uniform(-0.05, 0.05, 3) + [0.0, 0.0, shapes[name].radius_m]
        held = Held(name, T_tcp_part)
    q_other = rng.uniform(-np.pi, np.pi, 6)
    q_other[2] = rng.uniform(-np.pi, np.pi)
    if held is not None and rng.uniform() < 0.7:
        held = Held(held.part, held.T_tcp_part, free=True)
    layout = Layout(q_other, placed, touching, held)
    counters = Counters()
    margin = 0.015 if coarse else 0.0
    settings = CheckSettings(counters, floor_z=-1e-4, margin_m=margin)
    fast = ArmScene(models["A"], models["B"], shapes, layout, settings)
    exact_settings = CheckSettings(counters, floor_z=-1e-4, margin_m=margin, validity="exact")
    exact = ArmScene(models["A"], models["B"], shapes, layout, exact_settings)

    qs = list(rng.uniform(-np.pi, np.pi, size=(40, 6)))
    qs += _near_parts(rng, assembly, cell.kinematics("A"), 80)
    qs = np.array(qs)
    verdict_fast = np.array([fast(q) for q in qs])
    verdict_exact = np.array([exact(q) for q in qs])
    wrong = np.flatnonzero(verdict_fast != verdict_exact)
    assert wrong.size == 0, f"fast differs from exact at {qs[wrong[:3]].round(3).tolist()}"
    order = rng.permutation(len(qs)).astype(np.int64)
    expected = next((k for k, i in enumerate(order) if not verdict_exact[i]), -1)
    assert fast.first_invalid(qs, order) == expected


def test_convex_bound_never_exceeds_the_distance_to_the_mesh():
    assembly = _world("table")[0]
    rng = np.random.default_rng(0)
    for part in assembly.parts:
        bound = convex_bound(part.mesh)
        lo, hi = part.mesh.bounds
        pts = rng.uniform(lo - 0.1, hi + 0.1, size=(300, 3))
        lower = (pts @ bound.planes[:, :3].T - bound.planes[:, 3]).max(axis=1)
        _, true, _ = trimesh.proximity.closest_point(part.mesh, pts)
        outside = lower > 0
        assert np.all(lower[outside] <= true[outside] + 1e-9)
        corners_hull = trimesh.convex.convex_hull(bound.corners)
        assert np.all(corners_hull.contains(part.mesh.vertices) | _on_surface(corners_hull, part))


def _on_surface(hull: trimesh.Trimesh, part) -> np.ndarray:
    _, d, _ = trimesh.proximity.closest_point(hull, part.mesh.vertices)
    return d < 1e-7


def _random_primitive(rng):
    kind = int(rng.integers(3))
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    T[:3, 3] = rng.uniform(-0.15, 0.15, 3)
    half, radius = rng.uniform(0.005, 0.1), rng.uniform(0.005, 0.06)
    box = rng.uniform(0.005, 0.08, 3)
    if kind == P.CAPSULE:
        geom = coal.Capsule(radius, 2 * half)
    elif kind == P.CYLINDER:
        geom = coal.Cylinder(radius, 2 * half)
    else:
        geom = coal.Box(*(2 * box))
    cap = (0.0, float(np.linalg.norm(box))) if kind == P.BOX else (half, radius)
    tf = coal.Transform3s(T[:3, :3].copy(), T[:3, 3].copy())
    return (T, kind, half, radius, box, *cap), geom, tf


def test_primitives_called_apart_are_apart():
    rng = np.random.default_rng(1)
    s0, s1 = np.empty((2, 3)), np.empty((2, 3))
    apart = 0
    for _ in range(3000):
        a, ga, ta = _random_primitive(rng)
        b, gb, tb = _random_primitive(rng)
        gap = float(rng.choice([0.0, 0.015]))
        if P.shapes_apart(*a, *b, gap, s0, s1):
            apart += 1
            d = coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), coal.DistanceResult())
            assert d > gap - 1e-9
    assert apart > 500  # the test decides often enough to matter
