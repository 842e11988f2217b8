"""The validator accuses only on real shapes: a contact with a part's approximate shape
(its hull, CoACD's pieces) is confirmed on its real mesh, with the arms' and tools'
shapes the planner certifies with, before it fails a plan; an unconfirmed one is a
note with its depth. Real collisions still fail: through a curved shell, and in
corrupted copies of a shipped plan whose parts collide as hulls."""

from __future__ import annotations

import lzma
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_sim import Builder, box, make_plan, translate

from furniplan.geometry import Assembly, Part
from furniplan.grasps import Grasp
from furniplan.io import load_plan_and_assembly
from furniplan.plan import Plan, Step
from furniplan.robot import ArmKinematics, VacuumTool, arm_model, tool_from_dict
from furniplan.sim import validate_plan

REPO = Path(__file__).resolve().parents[2]
SHIPPED_PLAN = REPO / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"


def arch(r_in: float = 0.12, r_out: float = 0.14, length: float = 0.2, n: int = 24):
    """A curved shell over the x axis (a seat's open underside, a bent backrest): two
    half-cylinder surfaces, its ends and feet left open, so it collides as its hull,
    the solid half-cylinder."""
    t = np.linspace(0.0, np.pi, n + 1)
    rings = [
        [(x, r * np.cos(a), r * np.sin(a)) for x in (-length / 2, length / 2) for a in t]
        for r in (r_out, r_in)
    ]
    m = n + 1
    faces = []
    for layer, flip in ((0, False), (1, True)):
        o = layer * 2 * m
        for k in range(n):
            quad = (o + k, o + k + 1, o + m + k + 1, o + m + k)
            for tri in ((quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])):
                faces.append(tri[::-1] if flip else tri)
    return trimesh.Trimesh(np.array(rings[0] + rings[1]), np.array(faces), process=False)


def open_part(name: str, mesh: trimesh.Trimesh, at: np.ndarray) -> Part:
    """A part whose mesh is not closed, framed at its hull's centroid, posed at ``at``."""
    world = mesh.copy().apply_translation(at)
    centre = world.convex_hull.center_mass
    return Part(
        name=name,
        source="test",
        mesh=world.copy().apply_translation(-centre),
        T_world_part=translate(centre),
        volume_m3=float(world.convex_hull.volume),
        thickness_m=0.02,
        axes=np.eye(3),
        planar_faces=(),
        watertight=False,
        volume_method="hull",
    )


def block_under_arch(approach: tuple[float, float, float]) -> tuple[Plan, Assembly]:
    """Arm A slides a block in under the arch (standing on a stand 0.15 m up), its cup
    on the block's +x face, coming from ``approach`` (an offset from the final pose)."""
    shell = open_part("arch", arch(), np.array([-0.08, 0.0, 0.15]))
    block = box("block", (0.06, 0.06, 0.06), (-0.08, 0.0, 0.181))
    asm = Assembly("arch", "test", (shell, block), np.eye(4), "m")
    grasp = np.eye(4)
    grasp[:3, 3] = [0.03, 0.0, 0.0]
    grasp[:3, :3] = [[0, 0, -1], [0, 1, 0], [1, 0, 0]]  # tool z along -x, into the face
    b = Builder()
    staged = translate([0.3, 0.4, 0.2])
    segs = b.place("A", block, staged, grasp, approach=approach)
    first = Step(0, "arch", "B", None, Grasp(np.eye(4), 0), shell.T_world_part, (), 0, 0)
    second = Step(1, "block", "A", None, Grasp(grasp, 0), staged, tuple(segs), 0.0, b.t["A"])
    return make_plan([first, second]), asm


def test_a_contact_with_the_hull_of_a_curved_shell_is_a_note_not_a_failure() -> None:
    plan, asm = block_under_arch((0.14, 0.0, 0.0))
    report = validate_plan(plan, asm)
    assert report.ok, report.summary()
    notes = [n for n in report.notes if "on its real mesh: not a collision" in n]
    assert notes and all("approximate shape of 'arch'" in n for n in notes), report.notes
    assert any("arm A tool x part 'arch'" in n for n in notes)
    # The note gives the depth on the hull and on the mesh.
    for n in notes:
        assert " mm deep on the approximate shape" in n and "0.0 mm on its real mesh" in n


def test_a_block_driven_through_the_shell_still_fails() -> None:
    plan, asm = block_under_arch((0.14, 0.0, 0.12))  # in from above, through the shell
    report = validate_plan(plan, asm)
    assert not report.ok
    assert any({c.body_a, c.body_b} == {"part 'arch'", "part 'block'"} for c in report.collisions)


# -- corrupted copies of a shipped plan, its parts open (colliding as hulls) ----------


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> tuple[Plan, Assembly]:
    path = tmp_path_factory.mktemp("shipped") / "plan.json"
    path.write_bytes(lzma.decompress(SHIPPED_PLAN.read_bytes()))
    plan, asm = load_plan_and_assembly(path, REPO / "examples" / "box")
    parts = []
    for p in asm.parts:  # one face taken off each panel: an open mesh, its hull the panel
        keep = ~np.isclose(p.mesh.face_normals @ np.array([1.0, 0.0, 0.0]), 1.0)
        mesh = trimesh.Trimesh(p.mesh.vertices, p.mesh.faces[keep], process=False)
        assert not mesh.is_watertight
        parts.append(replace(p, mesh=mesh, watertight=False))
    return plan, replace(asm, parts=tuple(parts))


def _kinematics(plan: Plan, arm: str) -> ArmKinematics:
    tool = tool_from_dict(plan.tools[arm]) if arm in plan.tools else VacuumTool()
    return ArmKinematics(arm_model(plan.arm_model), plan.T_world_base[arm], tool.T_flange_tcp)


def _with_segment(plan: Plan, step: int, kind: str, change) -> Plan:  # noqa: ANN001
    """``plan`` with the first ``kind`` segment of ``step``'s own arm changed."""
    steps = list(plan.steps)
    st = steps[step]
    segs = list(st.segments)
    k = next(i for i, s in enumerate(segs) if s.kind == kind and s.arm == st.arm)
    segs[k] = change(segs[k])
    steps[step] = replace(st, segments=tuple(segs))
    return replace(plan, steps=tuple(steps))


@pytest.mark.slow
def test_a_shipped_plan_of_open_parts_passes_and_its_corrupted_copies_fail(shipped) -> None:
    plan, asm = shipped
    clean = validate_plan(plan, asm)
    assert clean.ok, clean.summary()

    # An arm moved into a part: the cup driven 30 mm past the face it comes to.
    st = plan.steps[2]
    kin = _kinematics(plan, st.arm)

    def deeper(seg):  # noqa: ANN001, ANN202
        T = kin.tcp(seg.q[-1])
        T[:3, 3] += 0.03 * T[:3, 2]
        q = seg.q.copy()
        q[-1] = kin.ik_closest(T, seg.q[-1])
        return replace(seg, q=q)

    report = validate_plan(_with_segment(plan, 2, "approach", deeper), asm)
    assert not report.ok
    assert any(
        {c.body_a, c.body_b} == {f"arm {st.arm} tool", f"part {st.part!r}"}
        for c in report.collisions
    ), report.summary()

    # A part left 5 mm off: the grasp recorded 5 mm along the tool from where it is.
    g = plan.steps[3].grasp
    T = g.T_part_tcp.copy()
    T[:3, 3] += 0.005 * T[:3, 2]
    steps = list(plan.steps)
    steps[3] = replace(steps[3], grasp=replace(g, T_part_tcp=T))
    report = validate_plan(replace(plan, steps=tuple(steps)), asm)
    assert not report.ok
    off = [p for p in report.pose_errors if not p.ok and p.part == plan.steps[3].part]
    assert off and all(4.0 < p.position_mm < 6.0 for p in off), report.summary()
