"""Staging that stands in a real cell: a staged part must be tilted at least
``Tolerances.staged_tip_rad`` (10°) before it falls, or stand in a staging rack that
keeps it steady, or it is refused as needing a fixture; ``validate --physics``
tilts each staged part 2° and lets it go.

The meshes are generated: a bent-rod U frame (a chair's leg frame: on its rod ends
it tips at about 1.5°, so it waits in a rack), a tall thin leg (on its end,
2.5–3.3°: thin both ways, no rack holds it) and a box.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_from_meshes

from furniplan.config import Tolerances
from furniplan.errors import NoPlanPossible
from furniplan.grasps.tool_grasps import tool_grasps
from furniplan.robot import ROBOTIQ_2F85, VacuumTool
from furniplan.staging import StagingLimits, rest_tip_deg, resting_rotation, stability

ROD_R, SIDES = 0.0063, 20  # the chair's 12.6 mm rod of 20 facets


def tube(path: np.ndarray, radius: float = ROD_R, sides: int = SIDES) -> trimesh.Trimesh:
    """A closed rod of ``sides`` facets along the polyline ``path`` (n, 3), its ends capped."""
    rings = []
    normal = np.cross(path[1] - path[0], [0.0, 1.0, 0.0])
    if np.linalg.norm(normal) < 1e-9:
        normal = np.cross(path[1] - path[0], [1.0, 0.0, 0.0])
    for k, p in enumerate(path):
        t = path[min(k + 1, len(path) - 1)] - path[max(k - 1, 0)]
        t /= np.linalg.norm(t)
        # Parallel transport keeps the rings from twisting round the bends.
        normal = normal - (normal @ t) * t
        normal /= np.linalg.norm(normal)
        side = np.cross(t, normal)
        a = 2.0 * np.pi * np.arange(sides) / sides
        rings.append(p + radius * (np.outer(np.cos(a), normal) + np.outer(np.sin(a), side)))
    v = np.vstack([*rings, path[0], path[-1]])
    n, first, last = len(path), len(v) - 2, len(v) - 1
    faces = []
    for k in range(n - 1):
        for j in range(sides):
            a, b = k * sides + j, k * sides + (j + 1) % sides
            faces += [[a, b + sides, b], [a, a + sides, b + sides]]
    for j in range(sides):
        faces.append([first, (j + 1) % sides, j])
        faces.append([last, (n - 1) * sides + j, (n - 1) * sides + (j + 1) % sides])
    mesh = trimesh.Trimesh(v, np.array(faces), process=True)
    mesh.fix_normals()
    return mesh


def u_frame(width: float = 0.40, height: float = 0.45, bend: float = 0.06) -> trimesh.Trimesh:
    """A U of rod in the xz plane, standing on its two rod ends at z = 0, its corners
    bent round at radius ``bend``: a bent-rod chair's leg frame."""
    half = width / 2
    a = np.linspace(0.0, np.pi / 2, 9)
    corner_r = np.c_[half - bend + bend * np.sin(a), np.zeros(9), height - bend + bend * np.cos(a)]
    up_right = np.vstack([[half, 0.0, 0.0], corner_r[::-1]])  # foot to the top bar
    path = np.vstack([up_right * [-1.0, 1.0, 1.0], up_right[::-1]])
    keep = np.r_[True, np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-9]
    return tube(path[keep])


def test_the_generated_u_frame_is_a_closed_rod() -> None:
    frame = u_frame()
    assert frame.is_watertight and frame.volume > 0
    assert frame.extents == pytest.approx((0.40 + 2 * ROD_R, 2 * ROD_R, 0.45 + ROD_R), abs=2e-3)


def test_the_u_frame_is_staged_lying_down_in_a_rack_or_refused_naming_a_fixture() -> None:
    from furniplan.staging import part_rack

    asm = assembly_from_meshes("frame", {"frame": u_frame()})
    part = asm.part("frame")
    grasps = [c.grasp for c in tool_grasps(ROBOTIQ_2F85, part, asm, present=())]
    assert grasps
    lying = racked = refused = 0
    limits = StagingLimits(jaws=ROBOTIQ_2F85)
    for g in grasps:
        try:
            R = resting_rotation(part, g, limits)
        except NoPlanPossible as err:
            assert "needs a fixture" in err.reason, err.reason
            refused += 1
            continue
        rack = part_rack(part, g, R, limits)
        if rack is None:
            # Never on its rod ends (1.5°) on the bare floor: flat, one rod's thickness high.
            assert rest_tip_deg(part, R) >= 10.0
            assert float(np.ptp((part.mesh.vertices @ R.T)[:, 2])) < 4 * ROD_R
            lying += 1
        else:
            # On its rod ends only between a rack's walls, steady along them.
            assert rest_tip_deg(part, R) < 10.0 <= rack.tip_deg
            racked += 1
    assert lying + racked + refused == len(grasps)
    assert racked
    # Stood on its rod ends, as the chair's frames were, it tips at under 2°.
    assert rest_tip_deg(part, np.eye(3)) < 2.0


def test_a_tall_thin_leg_is_never_stood_on_end() -> None:
    leg = trimesh.creation.box((0.04, 0.04, 0.70))
    leg.apply_translation((0.0, 0.0, 0.35))
    asm = assembly_from_meshes("leg", {"leg": leg})
    part = asm.part("leg")
    on_end = rest_tip_deg(part, np.eye(3))
    assert on_end == pytest.approx(math.degrees(math.atan2(0.02, 0.35)), abs=0.05)  # 3.3°
    tools = [(ROBOTIQ_2F85, {"jaws": ROBOTIQ_2F85}), (VacuumTool(), {})]
    lying = 0
    for tool, how in tools:
        grasps = [c.grasp for c in tool_grasps(tool, part, asm, present=())]
        assert grasps, tool.label
        for g in grasps:
            try:
                R = resting_rotation(part, g, StagingLimits(**how))
            except NoPlanPossible:
                continue  # refused (a grasp from its end, fingers into the floor): never stood up
            assert rest_tip_deg(part, R) >= 10.0
            assert float(np.ptp((part.mesh.vertices @ R.T)[:, 2])) < 0.05  # lying
            lying += 1
    assert lying  # the cup on a long side at least


def test_the_least_tipping_angle_is_the_setting() -> None:
    # A leg 15 mm inside its end's edge, 350 mm up, tips at 2.5°: it stands only for
    # a setting below that; and a low strip far inside stands for the default.
    assert math.degrees(Tolerances().staged_tip_rad) == pytest.approx(10.0)
    assert stability(0.015, 0.35, 0.005, 10.0) == 0
    assert stability(0.015, 0.35, 0.005, 2.0) == 2
    assert stability(0.002, 0.005, 0.005, 10.0) == 1
    leg = trimesh.creation.box((0.03, 0.03, 0.70))
    asm = assembly_from_meshes("leg", {"leg": leg})
    part = asm.part("leg")
    end = next(
        c.grasp
        for c in tool_grasps(ROBOTIQ_2F85, part, asm, present=())
        if abs(c.grasp.T_part_tcp[2, 2]) > 0.99  # the approach along the leg
    )
    R = resting_rotation(part, end, StagingLimits(jaws=ROBOTIQ_2F85, min_tip_deg=2.0))
    assert rest_tip_deg(part, R) >= 2.0
    with pytest.raises(NoPlanPossible, match=r"tips at 2\.5°.*needs a fixture or a rack"):
        resting_rotation(part, end, StagingLimits(jaws=ROBOTIQ_2F85))


def knife_edge(T_staged: np.ndarray, width: float, height: float) -> np.ndarray:
    """``T_staged`` of a box lying flat (``width`` across y, ``height`` tall) turned about
    x until its centre of mass stands right above its long bottom edge."""
    turn = math.pi / 2 - math.atan2(height, width)
    R = trimesh.transformations.rotation_matrix(turn, (1.0, 0.0, 0.0))[:3, :3]
    T = T_staged.copy()
    T[:3, :3] = R @ T_staged[:3, :3]
    T[2, 3] = math.hypot(width, height) / 2.0  # the edge on the floor, the centre above it
    return T


def test_the_disturbance_check_catches_a_part_staged_on_a_knife_edge() -> None:
    from dataclasses import replace

    from test_sim import stack_assembly, stack_plan

    from furniplan.sim import convex_pieces, staged_falls, ur_geometry, validate_plan

    asm = stack_assembly()
    plan = stack_plan(asm)
    geometry = ur_geometry(plan.arm_model, plan.tool_length_m, plan.cup_diameter_m, plan.tools)
    meshes = {p.name: p.mesh for p in asm.parts}
    pieces = {p.name: convex_pieces(p.mesh).pieces for p in asm.parts}
    assert staged_falls(plan, geometry, meshes, pieces) == ()  # both lie flat
    # The corrupted copy: the 20 × 15 × 5 cm top balanced on its long edge, where
    # MuJoCo left alone would keep it up.
    top = plan.steps[1]
    edge = replace(top, T_world_staged=knife_edge(top.T_world_staged, 0.15, 0.05))
    bad = replace(plan, steps=(plan.steps[0], edge))
    assert rest_tip_deg(asm.part("top"), edge.T_world_staged[:3, :3]) < 0.5
    falls = staged_falls(bad, geometry, meshes, pieces)
    assert [(f.step, f.part) for f in falls] == [(1, "top")]
    assert falls[0].rotated_deg > 10.0  # over onto a side
    report = validate_plan(bad, asm, physics=True)
    assert not report.ok
    assert any("staged part 'top' falls when tilted 2°" in f for f in report.staged_falls)
    assert "staged part falls" in report.summary()


def test_the_u_frame_alone_is_picked_by_the_jaws_from_a_rack() -> None:
    # Every 2F-85 grasp of the frame lying flat puts the open fingers into the floor, and
    # on its rod ends it tips at 1.3°: it waits standing in a rack of two walls.
    from furniplan.plan_options import plan_config
    from furniplan.two_arm import check_graspable

    asm = assembly_from_meshes("frame", {"frame": u_frame()})
    check_graspable(asm, plan_config({"tool": "2f85"}))  # raises when refused
