"""Staging racks (``staging/rack.py``): a part the floor cannot hold steady stands
between two low walls, the tool clear above them, and MuJoCo keeps it standing there.

The meshes are generated: the bent-rod U frame of a chair (on its rod ends it tips at
about 1.4°, so the 2F-85 is refused from the floor: it needs a fixture or a rack), and
a thin plate stood on its edge.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_from_meshes
from test_staging_stands import u_frame

from furniplan.grasps import Grasp
from furniplan.grasps.tool_grasps import tool_grasps
from furniplan.robot import ROBOTIQ_2F85
from furniplan.sim import PartBody, build_scene, pose_error, ur_geometry
from furniplan.staging import (
    GAP_M,
    MAX_LEAN_DEG,
    MAX_WALL_M,
    NeedsFixture,
    Rack,
    rack_for,
    rack_obstacles,
    rest_tip_deg,
    tool_points_part,
    tool_resting_rotation,
)


def top_grasp(part_name: str, mesh: trimesh.Trimesh) -> tuple[object, Grasp]:
    """The part, and the 2F-85 grasp of its top coming down the steepest."""
    asm = assembly_from_meshes(part_name, {part_name: mesh})
    part = asm.part(part_name)
    grasps = [c.grasp for c in tool_grasps(ROBOTIQ_2F85, part, asm, present=())]
    top = float(part.mesh.vertices[:, 2].max())
    # Round its top (a rod) the pairs lean: the one coming down steepest.
    near_top = [g for g in grasps if g.T_part_tcp[2, 3] > top - 0.03]
    best = min(near_top, key=lambda g: float(g.T_part_tcp[2, 2]))
    assert best.T_part_tcp[2, 2] < -0.85, "the generated part has a grasp from above"
    return part, best


def test_a_rack_s_walls_stay_below_the_lift_out_of_it() -> None:
    # The lift takes the part up 10 cm: clear of the walls by the coarse search's margin.
    from furniplan.two_arm import COARSE_MARGIN_M, PRE_GRASP_M

    wall_h = GAP_M / math.sin(math.radians(MAX_LEAN_DEG))
    assert wall_h <= MAX_WALL_M <= PRE_GRASP_M - COARSE_MARGIN_M


def test_the_u_frame_refused_by_the_floor_stands_in_a_rack() -> None:
    part, grasp = top_grasp("frame", u_frame())
    # Stood on its rod ends the floor alone would let it fall at 1.4°.
    assert rest_tip_deg(part, np.eye(3)) < 2.0
    with pytest.raises(NeedsFixture):
        tool_resting_rotation(part, grasp, ROBOTIQ_2F85)
    rack = rack_for(part, np.eye(3), tool_points_part(ROBOTIQ_2F85, grasp), 10.0, 0.003)
    assert isinstance(rack, Rack), rack
    # Walls along the frame's 40 cm width, low enough to lean on within 1.5°.
    assert abs(rack.along[0]) == pytest.approx(1.0, abs=1e-6)
    assert rack.lean_deg <= MAX_LEAN_DEG + 1e-9
    # Along the walls it stands on feet 40 cm apart, its centre of mass well up: steady.
    assert rack.tip_deg > 25.0
    # The walls stand GAP_M clear of the rod, one on each side.
    half_thick = float(part.mesh.vertices[:, 1].max())
    inner = sorted(float(T[1, 3]) for T, _ in rack.walls)
    wall_half = rack.walls[0][1][1]
    assert inner[0] + wall_half == pytest.approx(-half_thick - GAP_M, abs=1e-6)
    assert inner[1] - wall_half == pytest.approx(half_thick + GAP_M, abs=1e-6)


def test_a_rack_is_refused_where_the_fingers_come_down_to_its_walls() -> None:
    # The grasp point moved to 50 mm above the floor: the open fingers would meet the walls.
    part, grasp = top_grasp("frame", u_frame())
    low = grasp.T_part_tcp.copy()
    floor = float(part.mesh.vertices[:, 2].min())
    low[2, 3] = floor + 0.05
    grasp_low = Grasp(low, grasp.face_index, width_m=grasp.width_m)
    why = rack_for(part, np.eye(3), tool_points_part(ROBOTIQ_2F85, grasp_low), 10.0, 0.003)
    assert isinstance(why, str) and "in the way of the tool" in why


def test_a_rack_is_refused_when_the_part_would_still_tip_along_its_walls() -> None:
    # A 12 mm rod 30 cm tall on its end tips both ways: walls on two sides do not help.
    rod = trimesh.creation.box((0.012, 0.012, 0.30))
    rod.apply_translation((0.0, 0.0, 0.15))
    part, grasp = top_grasp("rod", rod)
    why = rack_for(part, np.eye(3), tool_points_part(ROBOTIQ_2F85, grasp), 10.0, 0.003)
    assert isinstance(why, str) and "tip along the walls" in why


def plate() -> trimesh.Trimesh:
    """A 6 mm plate, 30 cm wide, 40 cm tall, stood on its long edge (tips at 0.9°)."""
    mesh = trimesh.creation.box((0.30, 0.006, 0.40))
    mesh.apply_translation((0.0, 0.0, 0.20))
    return mesh


def settle(part: object, T0: np.ndarray, obstacles: tuple) -> float:
    """How far (degrees) the plate, let go at ``T0``, has turned after 2 s in MuJoCo
    among ``obstacles`` (the cell's fixed boxes)."""
    geometry = ur_geometry("ur5")
    boxes = tuple(
        (o.name, tuple(float(v) for v in o.T_world_box.ravel()), tuple(o.half_extents_m))
        for o in obstacles
    )
    from dataclasses import replace

    scene = build_scene(
        {}, replace(geometry, obstacles=boxes), [PartBody("plate", (part.mesh,), T0)]
    )
    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    for _ in range(int(round(2.0 / m.opt.timestep))):
        mujoco.mj_step(m, d)
    return pose_error(scene.part_pose("plate"), T0)[1]


def test_mujoco_keeps_a_plate_standing_in_its_rack_that_falls_on_the_bare_floor() -> None:
    part, grasp = top_grasp("plate", plate())
    assert rest_tip_deg(part, np.eye(3)) < 1.0
    rack = rack_for(part, np.eye(3), tool_points_part(ROBOTIQ_2F85, grasp), 10.0, 0.003)
    assert isinstance(rack, Rack), rack
    T_staged = np.eye(4)
    T_staged[:3, :3] = trimesh.transformations.rotation_matrix(0.7, (0, 0, 1))[:3, :3]
    T_staged[:2, 3] = (0.6, -0.3)
    T_staged[2, 3] = -float(part.mesh.vertices[:, 2].min())
    walls = rack_obstacles(rack, T_staged, "plate")
    assert len(walls) == 2
    # Tilted across past its floor tipping angle, just short of the wall, about its
    # bottom edge: let go.
    tilt = 0.9 * rack.lean_deg
    assert tilt > rest_tip_deg(part, np.eye(3))
    axis = T_staged[:3, :3] @ np.array([1.0, 0.0, 0.0])
    pivot = T_staged[:3, 3] - T_staged[2, 3] * np.array([0.0, 0.0, 1.0])
    pivot = pivot + T_staged[:3, :3] @ np.array([0.0, -0.003, 0.0])
    T0 = trimesh.transformations.rotation_matrix(math.radians(tilt), axis, pivot) @ T_staged
    on_floor = settle(part, T0, ())
    in_rack = settle(part, T0, walls)
    assert on_floor > 20.0  # over onto its side
    assert in_rack < 3.0  # leaning on the wall, standing


@pytest.fixture(scope="module")
def racked() -> tuple[object, object]:
    """The 6 mm plate alone, planned with the 2F-85 on both arms, as it stands: every
    grasp stages it on its edge, where the bare floor lets it fall at 0.9°."""
    from gripper_plans import plan_with_tools

    asm = assembly_from_meshes("plate", {"plate": plate()})
    return asm, plan_with_tools(asm, "2f85")


def test_a_plate_the_floor_cannot_hold_is_planned_staged_in_a_rack(racked) -> None:
    from furniplan.check import check_two_arm_plan

    asm, plan = racked
    assert plan.status == "planned", plan.reason
    (step,) = plan.steps
    assert step.staged_tip_deg is not None and step.staged_tip_deg < 1.0
    assert len(step.rack) == 2
    # The walls stand on the floor either side of the staged plate, below the fingers.
    for wall in step.rack:
        assert wall.T_world_box[2, 3] == pytest.approx(wall.half_extents_m[2], abs=1e-9)
    result = check_two_arm_plan(plan, asm)
    assert result.ok, result.problems


def test_plan_json_mujoco_and_the_checker_see_the_rack(racked, tmp_path) -> None:
    from dataclasses import replace

    from furniplan.check import check_two_arm_plan
    from furniplan.io import read_plan, write_plan
    from furniplan.sim import validate_plan

    asm, plan = racked
    path = write_plan(plan, tmp_path / "plan.json", asm)
    back = read_plan(path)
    (step,) = back.steps
    assert [w.name for w in step.rack] == [w.name for w in plan.steps[0].rack]
    assert np.allclose(step.rack[0].T_world_box, plan.steps[0].rack[0].T_world_box)
    report = validate_plan(back, asm, physics=True)
    assert report.ok, report.summary()
    # Without its rack, the staged plate falls in MuJoCo when tilted 2°.
    bare = replace(back, steps=(replace(step, rack=()),))
    assert any(
        "staged part 'plate' falls" in f
        for f in validate_plan(bare, asm, physics=True).staged_falls
    )
    # A wall moved onto the staged plate: the checker sees the plate sink into it.
    wall = step.rack[0]
    T = wall.T_world_box.copy()
    T[:3, 3] = step.T_world_staged[:3, 3] * [1.0, 1.0, 0.0] + [0.0, 0.0, T[2, 3]]
    moved = replace(step, rack=(replace(wall, T_world_box=T), step.rack[1]))
    result = check_two_arm_plan(replace(back, steps=(moved,)), asm)
    assert any("sinks into" in p for p in result.problems), result.problems
