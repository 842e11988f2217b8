"""MuJoCo replay: the arm model against ur_analytic_ik, and hand-made plans,
clean and deliberately broken, caught with the right bodies named."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import ur_analytic_ik

from furniplan.config import TOOL_LENGTH_M
from furniplan.geometry import Assembly, Part
from furniplan.grasps import Grasp
from furniplan.plan import Plan, Segment, Step
from furniplan.sim import (
    UR_MODELS,
    approximate_pieces,
    build_scene,
    convex_pieces,
    validate_plan,
)

SPEED = 0.8  # rad/s for the hand-made trajectories, under the π rad/s limit
REST = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])


def rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def translate(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def bases() -> dict[str, np.ndarray]:
    """The paper's cell: bases on 0.25 m pedestals, x axes towards the origin."""
    return {"A": translate([0.5, 0, 0.25]) @ rz(np.pi), "B": translate([-0.5, 0, 0.25])}


def make_part(name: str, mesh: trimesh.Trimesh) -> Part:
    """A Part at the pose of ``mesh`` (world coordinates), framed at its centroid."""
    c = mesh.center_mass
    local = mesh.copy()
    local.apply_translation(-c)
    return Part(
        name=name,
        source="test",
        mesh=local,
        T_world_part=translate(c),
        volume_m3=float(mesh.volume),
        thickness_m=float(min(mesh.extents)),
        axes=np.eye(3),
        planar_faces=(),
        watertight=True,
        volume_method="mesh",
    )


def box(name: str, extents, center) -> Part:
    m = trimesh.creation.box(extents)
    m.apply_translation(center)
    return make_part(name, m)


def ik(arm: str, T_world_tcp: np.ndarray, q_near: np.ndarray) -> np.ndarray:
    """The elbow-up solution nearest ``q_near`` that puts the cup face at ``T_world_tcp``."""
    T_flange_tcp = translate([0, 0, TOOL_LENGTH_M])
    T_base_flange = np.linalg.inv(bases()[arm]) @ T_world_tcp @ np.linalg.inv(T_flange_tcp)
    sols = ur_analytic_ik.ur5.inverse_kinematics(np.ascontiguousarray(T_base_flange))
    # each joint to its 2π-equivalent nearest the reference, elbow above the shoulder
    sols = [q_near + (np.asarray(q) - q_near + np.pi) % (2 * np.pi) - np.pi for q in sols]
    sols = [
        q for q in sols if np.sin(q[1]) < 0 and np.all(np.abs(q) <= [6.2, 6.2, 3.1, 6.2, 6.2, 6.2])
    ]
    assert sols, f"unreachable for arm {arm}: {T_world_tcp[:3, 3]}"
    return min(sols, key=lambda q: float(np.abs(q - q_near).max()))


class Builder:
    """Makes segments from Cartesian or joint paths, timed under the speed limit."""

    def __init__(self) -> None:
        self.q = {"A": REST.copy(), "B": REST.copy()}
        self.t = {"A": 0.0, "B": 0.0}

    def joints(self, arm: str, kind: str, qs: list[np.ndarray], part: str | None) -> Segment:
        qs = [self.q[arm]] + qs
        times = [self.t[arm]]
        for q0, q1 in zip(qs, qs[1:], strict=False):
            times.append(times[-1] + max(0.05, float(np.abs(q1 - q0).max()) / SPEED))
        self.q[arm], self.t[arm] = qs[-1], times[-1]
        return Segment(arm, kind, np.array(times), np.array(qs), part)

    def line(self, arm: str, kind: str, T0, T1, part: str | None, n: int = 40) -> Segment:
        """The TCP along the straight line T0 → T1 (same orientation)."""
        qs: list[np.ndarray] = []
        for s in np.linspace(0, 1, n + 1)[1:]:
            T = T0.copy()
            T[:3, 3] = (1 - s) * T0[:3, 3] + s * T1[:3, 3]
            qs.append(ik(arm, T, self.q[arm] if not qs else qs[-1]))
        return self.joints(arm, kind, qs, part)

    def wait(self, arm: str, until: float, part: str | None, kind: str = "hold") -> Segment:
        seg = Segment(arm, kind, np.array([self.t[arm], until]), np.array([self.q[arm]] * 2), part)
        self.t[arm] = until
        return seg

    def place(
        self,
        arm: str,
        part: Part,
        T_world_staged: np.ndarray,
        T_part_tcp: np.ndarray,
        *,
        target: np.ndarray | None = None,
        approach=(0.0, 0.0, 0.15),
        via: np.ndarray | None = None,
    ) -> list[Segment]:
        """transit, approach, lift, carry, insert: ``part`` from staging to ``target``
        (default: home), coming in along ``approach`` (an offset from the target)."""
        target = part.T_world_part if target is None else target
        back = translate([0, 0, -0.08])  # back off along the tool axis
        pick = T_world_staged @ T_part_tcp
        lifted = translate([0, 0, 0.15]) @ pick
        place = target @ T_part_tcp
        pre_place = translate(approach) @ place
        transit = [ik(arm, via, self.q[arm])] if via is not None else []
        transit.append(ik(arm, pick @ back, transit[-1] if transit else self.q[arm]))
        segs = [self.joints(arm, "transit", transit, None)]
        segs.append(self.line(arm, "approach", pick @ back, pick, None))
        segs.append(self.line(arm, "lift", pick, lifted, part.name))
        segs.append(self.joints(arm, "carry", [ik(arm, pre_place, self.q[arm])], part.name))
        segs.append(self.line(arm, "insert", pre_place, place, part.name))
        return segs

    def retract(self, arm: str, T_world_tcp: np.ndarray) -> Segment:
        return self.line(
            arm, "retract", T_world_tcp, T_world_tcp @ translate([0, 0, -0.1]), None, 4
        )


def down_grasp(part: Part) -> np.ndarray:
    """Cup on the top face centre, tool z pointing down into the part."""
    T = translate([0, 0, part.mesh.bounds[1, 2]])
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    return T


def side_grasp(part: Part) -> np.ndarray:
    """Cup on the -y face centre, tool z pointing +y into the part."""
    T = translate([0, part.mesh.bounds[0, 1], 0])
    T[:3, :3] = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
    return T


def make_plan(steps: list[Step], name: str = "test") -> Plan:
    return Plan("planned", name, "test", "ur5", bases(), None, tuple(steps))


def stack_assembly() -> Assembly:
    parts = (
        box("base", (0.30, 0.20, 0.10), (0, 0, 0.05)),
        box("top", (0.20, 0.15, 0.05), (0, 0, 0.125)),
    )
    return Assembly("stack", "test", parts, np.eye(4), "m")


def stack_plan(
    asm: Assembly,
    *,
    top_target: np.ndarray | None = None,
    top_via=None,
) -> Plan:
    """Arm B places the base from the side and holds it; arm A stacks the top on it."""
    base, top = asm.part("base"), asm.part("top")
    b = Builder()
    staged_base = translate([-0.2, 0.45, 0.05])
    staged_top = translate([0.3, 0.4, 0.025])
    g_base, g_top = side_grasp(base), down_grasp(top)
    segs0 = b.place("B", base, staged_base, g_base, approach=(0, 0, 0.12))
    step0 = Step(0, "base", "B", None, Grasp(g_base, 0), staged_base, tuple(segs0), 0.0, b.t["B"])
    b.t["A"] = b.t["B"]
    t1 = b.t["B"]
    segs1 = b.place("A", top, staged_top, g_top, target=top_target, via=top_via)
    place_tcp = (top.T_world_part if top_target is None else top_target) @ g_top
    segs1.append(b.retract("A", place_tcp))
    segs1.append(b.wait("B", b.t["A"], "base"))
    segs1.append(b.retract("B", base.T_world_part @ g_base))
    step1 = Step(1, "top", "A", "B", Grasp(g_top, 0), staged_top, tuple(segs1), t1, b.t["B"])
    return make_plan([step0, step1], asm.name)


# -- the arm model --------------------------------------------------------------


@pytest.mark.parametrize("model", sorted(UR_MODELS))
def test_flange_matches_ur_analytic_ik(model: str) -> None:
    scene = build_scene(bases(), UR_MODELS[model], [])
    fk = getattr(ur_analytic_ik, model).forward_kinematics
    rng = np.random.default_rng(7)
    for _ in range(40):
        q = rng.uniform(-np.pi, np.pi, 6)
        scene.set_arm("A", q)
        scene.kinematics()
        T_base_flange = np.linalg.inv(bases()["A"]) @ scene.site_pose(scene.flange_site["A"])
        np.testing.assert_allclose(T_base_flange, fk(*q), atol=1e-9)
        T_flange_tcp = np.linalg.inv(scene.site_pose(scene.flange_site["A"])) @ scene.tcp_pose("A")
        np.testing.assert_allclose(T_flange_tcp, translate([0, 0, TOOL_LENGTH_M]), atol=1e-9)


def test_upright_arms_touch_nothing() -> None:
    scene = build_scene(bases(), UR_MODELS["ur5"], [])
    for arm in "AB":
        scene.set_arm(arm, REST)
    scene.kinematics()
    assert scene.data.ncon == 0


def test_penetration_depth_of_stacked_boxes() -> None:
    asm = stack_assembly()
    pieces = {p.name: (p.mesh,) for p in asm.parts}
    from furniplan.sim import PartBody

    sunk = translate([0, 0, -0.01]) @ asm.part("top").T_world_part
    scene = build_scene(
        bases(),
        UR_MODELS["ur5"],
        [
            PartBody("base", pieces["base"], asm.part("base").T_world_part),
            PartBody("top", pieces["top"], sunk),
        ],
    )
    for arm in "AB":
        scene.set_arm(arm, REST)
    scene.kinematics()
    d = scene.data
    depth = {
        tuple(sorted(scene.geom_entity[g].label for g in d.contact.geom[k])): -d.contact.dist[k]
        for k in range(d.ncon)
    }
    assert depth[("part 'base'", "part 'top'")] == pytest.approx(0.01, abs=1e-4)


# -- convex decomposition -----------------------------------------------------


def l_bracket() -> trimesh.Trimesh:
    """An L whose hull holds the crook; its upright low enough for the wrist to pass."""
    a = trimesh.creation.box((0.4, 0.1, 0.02))
    a.apply_translation((0, 0, 0.01))
    b = trimesh.creation.box((0.02, 0.1, 0.15))
    b.apply_translation((-0.19, 0, 0.095))
    return trimesh.boolean.union([a, b])


def test_l_part_is_cut_into_exact_convex_pieces() -> None:
    mesh = l_bracket()
    cp = convex_pieces(mesh)
    assert cp.exact and len(cp.pieces) == 2
    assert sum(p.volume for p in cp.pieces) == pytest.approx(mesh.volume, rel=1e-6)
    assert all(p.volume == pytest.approx(p.convex_hull.volume, rel=1e-4) for p in cp.pieces)


def test_a_ring_cut_into_hulls_is_decomposed_closely_for_a_second_replay() -> None:
    """A faceted ring's cuts leave hulls that fill its middle; the validation replays
    a part colliding so with CoACD's pieces, which cover the ring closely and leave
    the middle empty."""
    from test_jaw_ridge import ring

    mesh = ring()
    middle = np.zeros((1, 3))
    cut = convex_pieces(mesh)
    # MuJoCo collides each piece by its hull.
    assert not cut.exact and any(p.convex_hull.contains(middle)[0] for p in cut.pieces)
    close = approximate_pieces(mesh)
    assert not any(p.contains(middle)[0] for p in close.pieces)
    # The rod's centre line lies inside the pieces, and they stand off it by little.
    a = np.linspace(0.0, 2 * np.pi, 90, endpoint=False)
    axis = np.c_[0.14 * np.cos(a), 0.14 * np.sin(a), np.zeros_like(a)]
    assert all(any(p.contains(q[None])[0] for p in close.pieces) for q in axis)
    surface = np.vstack([p.sample(200, seed=1) for p in close.pieces])
    assert trimesh.proximity.signed_distance(mesh, surface).min() > -2e-3


def test_part_in_the_crook_of_an_l_is_not_a_collision() -> None:
    """The L's hull would swallow a block sitting in its corner; its pieces do not."""
    asm = Assembly(
        "crook",
        "test",
        (make_part("bracket", l_bracket()), box("block", (0.1, 0.1, 0.1), (-0.13, 0, 0.07))),
        np.eye(4),
        "m",
    )
    block = asm.part("block")
    b = Builder()
    staged = translate([0.3, 0.4, 0.05])
    segs = b.place("A", block, staged, down_grasp(block))
    bracket_steps = Step(
        0, "bracket", "B", None, Grasp(np.eye(4), 0), asm.part("bracket").T_world_part, (), 0, 0
    )
    plan = make_plan(
        [
            bracket_steps,
            Step(
                1,
                "block",
                "A",
                None,
                Grasp(down_grasp(block), 0),
                staged,
                tuple(segs),
                0.0,
                b.t["A"],
            ),
        ]
    )
    report = validate_plan(plan, asm)
    assert not report.collisions, report.summary()
    assert any("'bracket' is not convex" in n for n in report.notes)


# -- whole plans -----------------------------------------------------------------


def test_clean_stack_validates() -> None:
    asm = stack_assembly()
    report = validate_plan(stack_plan(asm), asm, physics=True)
    assert report.ok, report.summary()
    finals = {p.part: p for p in report.pose_errors if p.kind == "final"}
    assert finals["top"].position_mm < 1e-3 and finals["base"].position_mm < 1e-3
    assert report.samples > 100 and report.replay_time_s > 0


def test_trajectory_shifted_into_the_assembly_is_caught() -> None:
    asm = stack_assembly()
    sunk = translate([0, 0, -0.04]) @ asm.part("top").T_world_part
    report = validate_plan(stack_plan(asm, top_target=sunk), asm)
    assert not report.ok
    hits = [c for c in report.collisions if {c.body_a, c.body_b} == {"part 'base'", "part 'top'"}]
    assert hits and hits[0].step == 1, report.summary()
    assert max(c.depth_m for c in hits) == pytest.approx(0.04, abs=2e-3)


def test_arm_driven_through_the_other_arm_is_caught() -> None:
    asm = stack_assembly()
    # arm A's transit dips into arm B's tool while B holds the base
    g_base = side_grasp(asm.part("base"))
    b_tool = asm.part("base").T_world_part @ g_base @ translate([0, 0, -0.06])
    via = translate(b_tool[:3, 3]) @ down_grasp(asm.part("top"))
    via[:3, 3] = b_tool[:3, 3]
    report = validate_plan(stack_plan(asm, top_via=via), asm)
    assert not report.ok
    pairs = {(c.body_a, c.body_b) for c in report.collisions if c.step == 1}
    assert ("arm A tool", "arm B tool") in pairs, report.summary()
    assert all("arm A" in (c.body_a + c.body_b) for c in report.collisions), report.summary()


def test_part_released_off_its_pose_is_caught() -> None:
    asm = stack_assembly()
    off = translate([0.05, 0, 0]) @ asm.part("top").T_world_part
    report = validate_plan(stack_plan(asm, top_target=off), asm)
    assert not report.ok and not report.collisions, report.summary()
    finals = {p.part: p for p in report.pose_errors if p.kind == "final"}
    assert finals["top"].position_mm == pytest.approx(50.0, abs=0.5) and not finals["top"].ok
    assert finals["base"].ok


def shelf_assembly() -> Assembly:
    """A side wall and a shelf fixed to its face: the shelf stands only once fastened."""
    parts = (
        box("side", (0.02, 0.30, 0.40), (-0.10, 0, 0.20)),
        box("shelf", (0.20, 0.30, 0.02), (0.01, 0, 0.20)),
    )
    return Assembly("shelf", "test", parts, np.eye(4), "m")


def shelf_first_plan(asm: Assembly) -> Plan:
    """The shelf first, let go hanging in the air; then the side wall beside it."""
    side, shelf = asm.part("side"), asm.part("shelf")
    b = Builder()
    staged_shelf = translate([0.3, 0.4, 0.01])
    g_shelf = down_grasp(shelf)
    segs0 = b.place("A", shelf, staged_shelf, g_shelf)
    segs0.append(b.retract("A", shelf.T_world_part @ g_shelf))
    step0 = Step(
        0, "shelf", "A", None, Grasp(g_shelf, 0), staged_shelf, tuple(segs0), 0.0, b.t["A"]
    )
    b.t["B"] = t1 = b.t["A"]
    staged_side = translate([-0.25, 0.4, 0.2])
    g_side = down_grasp(side)
    segs1 = b.place("B", side, staged_side, g_side, approach=(0, 0, 0.25))  # clear the shelf
    segs1.append(b.retract("B", side.T_world_part @ g_side))
    step1 = Step(1, "side", "B", None, Grasp(g_side, 0), staged_side, tuple(segs1), t1, b.t["B"])
    return make_plan([step0, step1], asm.name)


@pytest.mark.parametrize("fastened", [False, True])
def test_physics_finds_a_part_left_hanging(fastened: bool) -> None:
    asm = shelf_assembly()
    report = validate_plan(shelf_first_plan(asm), asm, physics=True, fastened=fastened)
    assert not report.collisions, report.summary()
    drifts = {(d.step, d.part) for d in report.unstable}
    assert (0, "shelf") in drifts, report.summary()
    assert not report.ok


def test_physics_skips_only_states_with_every_part_on_a_tool() -> None:
    from furniplan.sim import Weld, all_on_tools

    held = Weld(("part", "a"), ("tool", "A"))
    fastened = Weld(("part", "a"), ("part", "b"))
    assert not all_on_tools(["a", "b"], [held])
    assert all_on_tools(["a", "b"], [held, fastened])
    assert not all_on_tools(["a", "b"], [fastened])


def test_broken_plan_structure_is_reported() -> None:
    asm = stack_assembly()
    plan = stack_plan(asm)
    only_first = make_plan([plan.steps[0]])
    report = validate_plan(only_first, asm)
    assert not report.ok
    assert any("'top' is never placed" in e for e in report.errors)


def test_fastened_stack_stands() -> None:
    asm = stack_assembly()
    report = validate_plan(stack_plan(asm), asm, physics=True, fastened=True)
    assert report.ok and not report.unstable, report.summary()


def test_too_fast_and_discontinuous_motion_is_caught() -> None:
    asm = stack_assembly()
    plan = stack_plan(asm)
    step0 = plan.steps[0]
    transit = step0.segments[0]
    q = transit.q.copy()
    q[-1, 0] += 2.0  # joint 1 ends 2 rad off where the next segment starts
    times = transit.start_s + 0.2 * (transit.times - transit.start_s)  # five times faster
    fast = Segment(transit.arm, transit.kind, times, q, transit.part)
    broken = Step(
        0,
        step0.part,
        step0.arm,
        None,
        step0.grasp,
        step0.T_world_staged,
        (fast, *step0.segments[1:]),
        step0.start_s,
        step0.end_s,
    )
    report = validate_plan(make_plan([broken, plan.steps[1]]), asm)
    kinds = {(v.arm, v.joint, v.kind) for v in report.limit_violations}
    assert ("B", 1, "speed") in kinds and ("B", 1, "jump") in kinds, report.summary()
    assert not report.ok


DATA = Path(__file__).resolve().parents[3] / "shared" / "data" / "ikea-dev"


def load_ikea(name: str) -> Assembly:
    folder = DATA / name
    if not folder.is_dir():
        pytest.skip(f"test data {folder} absent")
    parts = tuple(make_part(f.stem, trimesh.load_mesh(f)) for f in sorted(folder.glob("*.stl")))
    return Assembly(name, str(folder), parts, np.eye(4), "m")


def test_real_non_convex_parts_are_cut_within_budget() -> None:
    asm = load_ikea("box_lekman_0858")
    from furniplan.sim import MAX_PIECES

    cut = 0
    for part in asm.parts:
        cp = convex_pieces(part.mesh)
        assert 1 <= len(cp.pieces) <= MAX_PIECES
        assert sum(p.volume for p in cp.pieces) >= part.mesh.volume * (1 - 1e-4)
        cut += len(cp.pieces) > 1
    assert cut >= 2  # the box's notched sides are cut, not swallowed by their hulls


def test_real_assembly_standing_still_has_only_its_own_overlaps() -> None:
    """Every part already home, no motion: the model's own overlaps are not collisions."""
    asm = load_ikea("bookcase_expedit_0374")
    steps = [
        Step(k, p.name, "A", None, Grasp(np.eye(4), 0), p.T_world_part, (), 0.0, 0.0)
        for k, p in enumerate(asm.parts)
    ]
    report = validate_plan(make_plan(steps, asm.name), asm)
    assert report.ok and not report.collisions, report.summary()


RENDER = """
import sys
sys.path.insert(0, sys.argv[1])
from test_sim import stack_assembly, stack_plan
from furniplan.sim.video import VideoSettings, render_replay
from furniplan.errors import ConfigError
asm = stack_assembly()
try:
    n = render_replay(stack_plan(asm), asm, sys.argv[2], VideoSettings(1, 8, 96, 72))
except ConfigError as exc:
    print(exc)
    sys.exit(3)
print(n)
"""


def test_replay_renders_to_a_gif(tmp_path: Path) -> None:
    out = tmp_path / "stack.gif"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    run = subprocess.run(
        [sys.executable, "-c", RENDER, str(Path(__file__).parent), str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if run.returncode == 3:
        pytest.skip(f"no offscreen OpenGL: {run.stdout.strip()}")
    assert run.returncode == 0, run.stderr
    from PIL import Image

    gif = Image.open(out)
    assert getattr(gif, "n_frames", 1) == int(run.stdout.split()[-1]) >= 2
    frame = np.asarray(gif.convert("RGB"))
    assert frame.shape == (72, 96, 3) and frame.std() > 5  # an image, not a blank
