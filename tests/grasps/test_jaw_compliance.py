"""The pads' compliance: flat rubber pads conform to faces not quite square to the
grasp axis (``furniplan.grasps.jaws.pads``), in the planner's search and in the
simulator's pick check alike.

A tube tapering 1.9° per side (its opposite faces 3.8° apart) and a faceted rod
whose opposite facets are 1–2° off parallel are gripped, each pad tilted against
its face by half that; every grasp found passes the checks made independently of
the search (``assert_checked``: free of the part, the simulator's pick check,
the torsion). A wedge at 10° is refused with the angle; a taper steeper than the
pads' friction cone (tan θ ≥ μ) slips out. A tapered tube standing on a board is
planned end to end by the jaws, and the plan passes the independent checker and
the MuJoCo replay.
"""

from __future__ import annotations

import numpy as np
import trimesh
from fixtures_geometry import assembly_from_meshes
from gripper_plans import plan_with_tools
from test_jaw_round import tube
from test_jaw_sampling import assert_checked, lifted

from furniplan.check import check_two_arm_plan
from furniplan.grasps import (
    MIN_OVERLAP_M,
    PAD_COMPLIANCE_M,
    Friction,
    GraspOptions,
    antipodal_candidates,
    explain_no_antipodal,
    max_slant_deg,
    pad_patches,
    slant_grip_n,
)
from furniplan.robot import ROBOTIQ_2F85
from furniplan.sim import jaws_on_surface, validate_plan

PAD = (ROBOTIQ_2F85.pad_width_m, ROBOTIQ_2F85.pad_length_m)


def uneven_rod(radius: float = 0.0063, length: float = 0.2) -> trimesh.Trimesh:
    """A rod of 20 facets along x whose opposite facets are 1.1–1.55° off parallel:
    each facet's normal turned from the regular 20-gon's, the first ten one way
    (0.5–0.95°), the other ten 0.6° the other."""
    k = np.arange(20)
    turn = np.where(k < 10, 0.5 + 0.05 * k, -0.6)
    phi = 2.0 * np.pi * (k + 0.5) / 20 + np.radians(turn)
    n = np.column_stack([np.cos(phi), np.sin(phi)])
    corners = []
    for i in range(20):  # where each facet's line meets the next one's
        a = np.stack([n[i], n[(i + 1) % 20]])
        corners.append(np.linalg.solve(a, [radius, radius]))
    yz = np.array(corners)
    ends = [np.column_stack([np.full(20, x), yz]) for x in (-0.5 * length, 0.5 * length)]
    return trimesh.convex.convex_hull(np.vstack(ends))


def wedge(angle_deg: float = 10.0) -> trimesh.Trimesh:
    """A block 40 mm thick at its middle whose two large faces are ``angle_deg``
    apart (each half of it off the vertical), 150 mm tall and 200 mm long: its
    other faces are farther apart than the jaws open."""
    t = np.tan(np.radians(0.5 * angle_deg))
    pts = [
        (s * (0.02 + t * z), y, z)
        for s in (-1.0, 1.0)
        for y in (-0.1, 0.1)
        for z in (-0.075, 0.075)
    ]
    return trimesh.convex.convex_hull(np.array(pts))


def _opposite_facet_angles(mesh: trimesh.Trimesh) -> np.ndarray:
    """Degrees off parallel of each side facet and the one most nearly opposite it."""
    side = np.unique(np.round(mesh.face_normals[np.abs(mesh.face_normals[:, 0]) < 0.5], 9), axis=0)
    c = np.clip(-(side @ side.T), -1.0, 1.0)
    return np.degrees(np.arccos(c.max(axis=1)))


def test_the_slant_the_pads_conform_to_follows_from_their_compliance() -> None:
    assert np.isclose(np.tan(np.radians(max_slant_deg())) * MIN_OVERLAP_M, PAD_COMPLIANCE_M)
    assert 3.0 < max_slant_deg() < 4.0
    assert max_slant_deg(2 * MIN_OVERLAP_M) < max_slant_deg()


def test_a_tube_tapering_1_9_degrees_a_side_is_gripped() -> None:
    asm, part = lifted("taper", tube(taper_deg=1.9))
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    T = np.array([c.grasp.T_part_tcp for c in grasps])
    w = np.array([c.grasp.width_m for c in grasps])
    found = pad_patches(part.mesh, ROBOTIQ_2F85, T, w)
    assert found.ok.all()
    # Each pad tilted against its face by half the 3.8° between them, not one pad
    # square and the other 3.8° off.
    assert np.all((found.slant_deg > 1.5) & (found.slant_deg < 2.3))
    for Ti, wi in zip(T, w, strict=True):
        miss, deg = jaws_on_surface(part.mesh, Ti, ROBOTIQ_2F85.approach_width_m(wi), PAD)
        assert miss <= 1.0 and deg == 0.0


def test_a_rod_with_facets_1_to_2_degrees_off_parallel_is_gripped() -> None:
    mesh = uneven_rod()
    off = _opposite_facet_angles(mesh)
    assert np.all((off > 1.0) & (off < 2.0))
    asm, part = lifted("rod", mesh)
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    T = np.array([c.grasp.T_part_tcp for c in grasps])
    w = np.array([c.grasp.width_m for c in grasps])
    found = pad_patches(part.mesh, ROBOTIQ_2F85, T, w)
    # On facets 1–2° off (each pad half that), or on the ridges between them (square).
    assert found.ok.all() and np.all((found.slant_deg > 0.4) | (found.slant_deg == 0.0))
    assert np.any(found.slant_deg > 0.4)


def test_a_wedge_at_10_degrees_is_refused_with_the_angle() -> None:
    asm, part = lifted("wedge", wedge(10.0))
    assert not antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    why = explain_no_antipodal(part, asm, ROBOTIQ_2F85, present=())
    assert "5.0° or more off square where the pads close" in why
    assert f"within {max_slant_deg():.1f}° of square" in why
    # The simulator's pick check refuses the same grip: each pad 5° off, 1.4°
    # beyond what the pads conform to.
    T = np.eye(4)
    T[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    T[:3, 3] = part.mesh.centroid
    miss, deg = jaws_on_surface(part.mesh, T, 0.06, PAD)
    assert miss == 0.0 and np.isclose(deg, 5.0 - max_slant_deg(), atol=0.05)


def test_a_taper_steeper_than_the_friction_cone_slips_out() -> None:
    assert slant_grip_n(ROBOTIQ_2F85, Friction(mu=0.03), np.array([1.9]))[0] == 0.0
    asm, part = lifted("taper", tube(taper_deg=1.9))
    slippery = Friction(mu=0.03, push_n=0.0)
    assert not antipodal_candidates(
        part, asm, ROBOTIQ_2F85, present=(), options=GraspOptions(friction=slippery)
    )
    why = explain_no_antipodal(
        part, asm, ROBOTIQ_2F85, present=(), options=GraspOptions(friction=slippery)
    )
    assert "friction left cannot hold its weight and the insertion push" in why


def standing_taper() -> dict[str, trimesh.Trimesh]:
    """A 16-sided tube, 50 mm across at its foot with 1.6 mm walls, 200 mm tall,
    tapering 1.9° a side, standing on a 300 mm board 20 mm thick."""
    h, slope = 0.2, np.tan(np.radians(1.9))
    ring = trimesh.creation.annulus(r_min=0.0234, r_max=0.025, height=h, sections=16)
    v = ring.vertices.copy()
    r = np.linalg.norm(v[:, :2], axis=1)
    v[:, :2] *= ((r - slope * (v[:, 2] + 0.5 * h)) / r)[:, None]
    tube_mesh = trimesh.Trimesh(v, ring.faces).apply_translation([0.0, 0.0, 0.02 + 0.5 * h])
    board = trimesh.creation.box(extents=(0.3, 0.3, 0.02)).apply_translation([0, 0, 0.01])
    return {"board": board, "tube": tube_mesh}


def test_a_tapered_tube_is_planned_by_the_jaws_and_passes_the_replay() -> None:
    asm = assembly_from_meshes("taper", standing_taper())
    plan = plan_with_tools(asm, "A=suction,B=2f85")
    assert plan.status == "planned"
    step = next(s for s in plan.steps if s.part == "tube")
    assert plan.tools[step.arm]["name"] == "2f85"
    g = step.grasp
    held = pad_patches(
        asm.part("tube").mesh, ROBOTIQ_2F85, g.T_part_tcp[None], np.array([g.width_m])
    )
    assert held.ok[0] and held.slant_deg[0] > 1.5  # the pads conform to the taper
    result = check_two_arm_plan(plan, asm)
    assert result.ok, result.problems
    report = validate_plan(plan, asm)
    assert report.ok, report
