"""Parallel-jaw grippers: tool geometry, antipodal grasps, refusals, plans with jaws.

The end-to-end plans are a small frame (two posts and a rail 18 × 30 mm, too
narrow for the 30 mm cup) so they stay quick; every plan passes the
independent two-arm checker, and the jaw plan also MuJoCo.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_from_meshes
from gripper_plans import frame_assembly, plan_with_tools
from old_plans import as_written_by

from furniplan.check import check_two_arm_plan
from furniplan.errors import ConfigError, NoPlanPossible
from furniplan.grasps import (
    Friction,
    GraspOptions,
    antipodal_candidates,
    explain_no_antipodal,
    explain_no_grasp,
)
from furniplan.io import plan_from_dict, plan_to_dict, read_plan, write_plan
from furniplan.plan import PLAN_FORMAT_VERSION
from furniplan.plan_options import plan_config
from furniplan.robot import ROBOTIQ_2F85, ROBOTIQ_2F140, VacuumTool, default_workcell, parse_tools
from furniplan.two_arm import check_graspable


@pytest.fixture(scope="module")
def frame():
    return frame_assembly()


_plan = plan_with_tools


def test_jaw_tool_geometry_puts_the_tcp_between_the_pads() -> None:
    tool = ROBOTIQ_2F85.with_opening(0.04)
    shapes = {s.name: s for s in tool.collision_shapes()}
    assert set(tool.contact_shapes) <= set(shapes)
    left, right = shapes["tool_pad_l"], shapes["tool_pad_r"]
    inner_l = left.T_flange_shape[0, 3] + left.half_extents_m[0]
    inner_r = right.T_flange_shape[0, 3] - right.half_extents_m[0]
    assert inner_l == pytest.approx(-0.02) and inner_r == pytest.approx(0.02)
    # The TCP lies on the flange axis at the pads' centre.
    assert left.T_flange_shape[2, 3] == pytest.approx(tool.T_flange_tcp[2, 3])
    swept = ROBOTIQ_2F85.for_grip(0.02)
    pad = {s.name: s for s in swept.collision_shapes()}["tool_pad_r"]
    lo = pad.T_flange_shape[0, 3] - pad.half_extents_m[0]
    hi = pad.T_flange_shape[0, 3] + pad.half_extents_m[0]
    assert lo == pytest.approx(0.01) and hi == pytest.approx(0.015 + swept.finger_thickness_m)
    with pytest.raises(ConfigError, match="stroke"):
        replace(ROBOTIQ_2F85, opening_m=0.2)


def test_tool_option_sets_both_arms_or_one_each() -> None:
    assert parse_tools("2f140") == {"A": "2f140", "B": "2f140"}
    assert parse_tools("A=suction,B=2F-85") == {"A": "suction", "B": "2f85"}
    with pytest.raises(ConfigError, match="the tools are"):
        parse_tools("A=hand")
    with pytest.raises(ConfigError, match="ARM=TOOL"):
        parse_tools("C=2f85")


def test_arm_model_carries_the_fingers_and_sees_them_at_the_floor() -> None:
    cell = default_workcell(tools={"A": ROBOTIQ_2F85})
    arm = cell.collision_model("A")
    names = [s.name for s in arm.shapes]
    assert "tool_palm" in names and "tool_pad_l" in names and "tool_cup" not in names
    assert "tool_cup" in [s.name for s in cell.collision_model("B").shapes]
    # Tool pointing down, the fingertips just below the floor: a collision of a pad.
    kin = cell.kinematics("A")
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.5, 0.4, 0.5 * ROBOTIQ_2F85.pad_length_m - 0.002]
    q = kin.ik(T)[0].q
    assert any(a.startswith("tool_pad") and b == "floor" for a, b in arm.colliding_pairs(q))


def test_antipodal_grasps_of_a_narrow_rail(frame) -> None:
    rail = frame.part("rail")
    assert "too narrow for the 30 mm suction cup" in explain_no_grasp(rail, frame)
    cands = antipodal_candidates(rail, frame, ROBOTIQ_2F85)
    assert cands
    mesh = rail.mesh
    for c in cands[:20]:
        T, w = c.grasp.T_part_tcp, c.grasp.width_m
        assert w == pytest.approx(0.018, abs=1e-6)
        pads = T[:3, 3] + np.outer([-0.5 * w, 0.5 * w], T[:3, 0])
        _, dist, tri = trimesh.proximity.closest_point(mesh, pads)
        assert dist.max() < 1e-6, "both pads on the part's surface"
        normals = mesh.face_normals[tri]
        assert normals[0] @ normals[1] < -0.95, "the faces gripped are opposite"
        assert abs(T[:3, 0] @ T[:3, 2]) < 1e-9, "approach across the grasp axis"


def test_friction_refuses_a_heavy_grip(frame) -> None:
    heavy = Friction(mu=0.5, density_kg_m3=2.0e5)  # 6.6 kg: over the payload
    assert not antipodal_candidates(
        frame.part("rail"), frame, ROBOTIQ_2F85, options=GraspOptions(friction=heavy)
    )
    why = explain_no_antipodal(
        frame.part("rail"), frame, ROBOTIQ_2F85, options=GraspOptions(friction=heavy)
    )
    assert "5 kg payload" in why


def test_a_part_wider_than_every_stroke_without_a_cup_face_is_refused_with_numbers() -> None:
    ball = trimesh.creation.icosphere(subdivisions=4, radius=0.15).apply_translation([0, 0, 0.15])
    asm = assembly_from_meshes("ball", {"drum": ball})
    config = plan_config({"tool": "A=suction,B=2f140"})
    with pytest.raises(NoPlanPossible) as err:
        check_graspable(asm, config)
    text = str(err.value)
    assert "'drum'" in text and "no assembly order can help" in text
    assert "300 mm" in text and "140 mm stroke" in text, text
    assert "30 mm suction cup" in text, text


def test_rail_too_narrow_for_the_cup_is_planned_with_the_2f85(frame, tmp_path) -> None:
    plan = _plan(frame, "2f85")
    assert plan.status == "planned"
    assert {a: t["name"] for a, t in plan.tools.items()} == {"A": "2f85", "B": "2f85"}
    rail = next(s for s in plan.steps if s.part == "rail")
    assert rail.grasp.face_index == -1 and rail.grasp.width_m == pytest.approx(0.018, abs=1e-6)
    result = check_two_arm_plan(plan, frame)
    assert result.ok, result.problems

    from furniplan.sim import validate_plan

    report = validate_plan(plan, frame)
    assert report.ok, report

    # plan.json round trip, and the same plan read as a 1.0 file: suction on both arms.
    path = write_plan(plan, tmp_path / "plan.json", frame)
    back = read_plan(path)
    assert back.tools == plan.tools
    assert [s.grasp.width_m for s in back.steps] == [s.grasp.width_m for s in plan.steps]
    d = json.loads(path.read_text())
    assert (
        d["format_version"] == PLAN_FORMAT_VERSION
        and d["workcell"]["tools"]["A"]["kind"] == "parallel"
    )
    old = tmp_path / "old.json"
    old.write_text(json.dumps(as_written_by("1.0", d)))
    one = read_plan(old)
    assert one.tools == {} and one.steps[0].grasp.width_m == 0.0
    assert plan_to_dict(one)["workcell"]["tools"]["B"]["name"] == "suction"
    assert plan_from_dict(plan_to_dict(back)).tools == plan.tools


def test_mixed_tools_plan_the_frame(frame) -> None:
    plan = _plan(frame, "A=suction,B=2f85")
    assert plan.status == "planned"
    assert plan.tools["A"]["kind"] == "suction" and plan.tools["B"]["name"] == "2f85"
    # Only the jaws hold the narrow rail.
    assert next(s for s in plan.steps if s.part == "rail").arm == "B"
    result = check_two_arm_plan(plan, frame, cup_diameter_m=VacuumTool().cup_diameter_m)
    assert result.ok, result.problems


def test_the_2f140_opens_wider_than_the_2f85() -> None:
    assert ROBOTIQ_2F140.max_width_m > ROBOTIQ_2F85.max_width_m
    assert ROBOTIQ_2F140.length_m > ROBOTIQ_2F85.length_m
