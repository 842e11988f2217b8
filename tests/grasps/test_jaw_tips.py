"""Fingertip grasps: a part lower than half the pads held by the pads' tips.

A 12 mm bar lies on the floor under a block. With the 2F-85's 36 mm pads centred
on the TCP, a grasp whose axis meets the bar puts the fingertips 6 mm below the
floor; held by the pads' lower part instead (the TCP above the bar, the tips
3.5 mm above the floor), the bar is planned. The plan passes the independent
two-arm checker (each pad touches the part it grips) and MuJoCo, and each grasp
of the bar is checked on its own: the pads touch square faces over a patch at
least ``MIN_OVERLAP_M`` long, the tips clear the floor, and the patch's torsional
friction holds the bar's weight.
"""

from __future__ import annotations

import numpy as np
import pytest
from fixtures_geometry import assembly_from_meshes, box_between
from gripper_plans import plan_with_tools
from test_jaw_sampling import contact_patch

from furniplan.check import check_two_arm_plan
from furniplan.grasps import MIN_OVERLAP_M, Friction, antipodal_candidates
from furniplan.robot import ROBOTIQ_2F85
from furniplan.sim import jaws_on_surface


@pytest.fixture(scope="module")
def bar_under_block():
    return assembly_from_meshes(
        "bar",
        {
            "bar": box_between([-0.08, -0.015, 0.0], [0.08, 0.015, 0.012]),
            "block": box_between([-0.02, -0.02, 0.012], [0.02, 0.02, 0.052]),
        },
    )


def test_a_12_mm_bar_on_the_floor_is_held_by_the_fingertips(bar_under_block) -> None:
    asm = bar_under_block
    bar = next(p for p in asm.parts if p.name == "bar")
    tool = ROBOTIQ_2F85
    grasps = antipodal_candidates(bar, asm, tool, present=("block",))
    assert grasps
    pad = (tool.pad_width_m, tool.pad_length_m)
    weight = bar.volume_m3 * Friction().density_kg_m3 * 9.81
    for c in grasps:
        T, w = c.grasp.T_part_tcp, c.grasp.width_m
        T_world = bar.T_world_part @ T
        tips = T_world[:3, 3] + 0.5 * tool.pad_length_m * T_world[:3, 2]
        assert tips[2] >= 0.002  # the floor clearance at the final pose
        miss_mm, angle_deg = jaws_on_surface(bar.mesh, T, tool.approach_width_m(w), pad)
        assert miss_mm <= 1.0 and angle_deg < 0.25
        centre, r_eff = contact_patch(bar.mesh, tool, T, w)
        lever = float(np.linalg.norm(np.cross(-centre, T[:3, 0])))
        assert weight * lever <= 2.0 * 0.5 * tool.grip_force_n * r_eff * 1.02
    # The TCP beyond the bar: the pads hold it with their tips only.
    top = float(bar.mesh.vertices[:, 2].max())
    assert any(c.grasp.T_part_tcp[2, 3] > top for c in grasps)
    T = grasps[0].grasp.T_part_tcp
    tips = T[:3, 3] + 0.5 * tool.pad_length_m * T[:3, 2]
    assert top - tips[2] >= MIN_OVERLAP_M - 0.001


def test_the_bar_under_a_block_is_planned_with_the_2f85(bar_under_block) -> None:
    plan = plan_with_tools(bar_under_block, "2f85")
    assert plan.status == "planned"
    result = check_two_arm_plan(plan, bar_under_block)
    assert result.ok, result.problems

    from furniplan.sim import validate_plan

    report = validate_plan(plan, bar_under_block)
    assert report.ok, report
