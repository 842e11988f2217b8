"""Staging a part that cannot lie with its grasp face straight up: a rail with a
ridged back (flat face 25.4 mm wide, sides 6.35 mm, a 3 mm ridge along its back).

A 19 mm cup fits only its flat face. Flat face up, the rail would balance on its
ridge; it lies on a slope of the ridge instead, low and stable (a few millimetres
inside its support, but tipped only past more than 10°), the cup coming down
tilted square to the flat face. The rail is then staged within reach, picked up
and placed between two posts, the plan passing the independent checker and
MuJoCo. A cell whose tools cannot pick the rail off the floor (the jaws, the 30 mm
cup) refuses it before any search.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_from_meshes, box_between

from furniplan.check import check_two_arm_plan
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.grasps.tool_grasps import tool_grasps
from furniplan.plan_options import plan_config
from furniplan.robot import ROBOTIQ_2F85, VacuumTool
from furniplan.sequence import plan_disassembly
from furniplan.staging import (
    MIN_TIP_DEG,
    StagingLimits,
    resting_rotation,
    support_of,
    tip_angle_deg,
    tool_points_part,
)
from furniplan.two_arm import check_graspable, plan_two_arm_assembly

HALF_W, SIDE, RIDGE, LENGTH = 0.0127, 0.00635, 0.003, 0.3
CUP = VacuumTool(cup_diameter_m=0.019)


def ridged_rail(z0: float = 0.0) -> trimesh.Trimesh:
    """The rail along x, ridge down at height ``z0``, flat face up ``SIDE + RIDGE`` above."""
    yz = np.array(
        [(-HALF_W, RIDGE), (0.0, 0.0), (HALF_W, RIDGE), (HALF_W, RIDGE + SIDE),
         (-HALF_W, RIDGE + SIDE)]
    )  # fmt: skip
    ends = [np.c_[np.full(len(yz), x), yz[:, 0], yz[:, 1] + z0] for x in (-LENGTH / 2, LENGTH / 2)]
    return trimesh.convex.convex_hull(np.vstack(ends))  # the profile is convex


@pytest.fixture(scope="module")
def frame():
    """Two posts and the rail between them, its flat face up at their tops."""
    top = 0.2
    z0 = top - SIDE - RIDGE
    return assembly_from_meshes(
        "ridged",
        {
            "post_a": box_between([-LENGTH / 2 - 0.04, -0.02, 0], [-LENGTH / 2, 0.02, top]),
            "post_b": box_between([LENGTH / 2, -0.02, 0], [LENGTH / 2 + 0.04, 0.02, top]),
            "rail": ridged_rail(z0),
        },
    )


def test_the_ridged_rail_lies_on_a_slope_of_its_ridge_for_the_cup(frame) -> None:
    rail = frame.part("rail")
    grasps = [c.grasp for c in tool_grasps(CUP, rail, frame, present=())]
    assert grasps  # only the flat face takes the 19 mm cup
    slope = np.degrees(np.arctan2(RIDGE, HALF_W))
    for g in grasps:
        R = resting_rotation(rail, g, StagingLimits(cup=CUP))
        z = R @ g.T_part_tcp[:3, 2]
        assert np.degrees(np.arccos(-z[2])) == pytest.approx(slope, abs=0.5)
        inside = support_of(rail, R)
        height = -float((rail.mesh.vertices @ R.T)[:, 2].min())
        assert 0.001 <= inside < 0.005  # not 5 mm inside, yet low:
        assert tip_angle_deg(inside, height) >= MIN_TIP_DEG
        lying = rail.mesh.vertices @ R.T
        cup = tool_points_part(CUP, g) @ R.T
        assert cup[:, 2].min() - lying[:, 2].min() >= 0.003  # the cup's rim off the floor


def test_the_jaws_still_refuse_the_rail_lying_flat_with_numbers(frame) -> None:
    # Across its 25.4 mm the pads meet only its 6.35 mm sides: lying on any side, the
    # fingertips would go into the floor or the rail would balance on its ridge.
    rail = frame.part("rail")
    jaw = [c.grasp for c in tool_grasps(ROBOTIQ_2F85, rail, frame, present=())]
    assert jaw
    for g in jaw:
        with pytest.raises(NoPlanPossible) as err:
            resting_rotation(rail, g, StagingLimits(jaws=ROBOTIQ_2F85))
        assert err.value.part == "rail"


def test_a_cell_whose_tools_cannot_pick_the_rail_off_the_floor_refuses_at_once(frame) -> None:
    # The 2F-85 grips the rail and the 30 mm cup does not fit it: before any search,
    # exit 3 (the jaw grasps are a sample) naming the part and why it cannot wait: the
    # jaws pick it only stood on its end, where it tips at 1.5°.
    config = plan_config({"tool": "A=suction,B=2f85"})
    pattern = r"2F-85 picks it up from the floor only where it would balance, tipping at 1\.5°"
    with pytest.raises(BudgetExhausted, match=pattern) as err:
        check_graspable(frame, config)
    assert err.value.part == "rail"
    check_graspable(frame, plan_config({"tool": "A=suction,B=2f85", "cup": 19}))


def test_the_ridged_rail_is_planned_with_a_19_mm_cup(frame) -> None:
    config = plan_config({"tool": "suction", "cup": 19, "orientation": "as-is"}, timeout_s=300.0)
    plan = plan_two_arm_assembly(frame, plan_disassembly(frame, config), None, config)
    assert plan.status == "planned"
    step = next(s for s in plan.steps if s.part == "rail")
    tool_z = step.T_world_staged[:3, :3] @ step.grasp.T_part_tcp[:3, 2]
    assert np.degrees(np.arccos(-tool_z[2])) > 5.0  # picked with the cup tilted
    # Each staged part's tipping angle is recorded, none under the 10° it must stand.
    assert all(s.staged_tip_deg is not None and s.staged_tip_deg >= 10.0 for s in plan.steps)
    result = check_two_arm_plan(plan, frame)
    assert result.ok, result.problems

    from furniplan.sim import validate_plan

    report = validate_plan(plan, frame)
    assert report.ok, report
