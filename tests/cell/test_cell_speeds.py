"""A cell's speed and acceleration limits (``arms.X.limits``): read, recorded and
read back; malformed limits refused naming the field; a plan in a slow cell keeps
them (joints and the tool tip), the checker and MuJoCo read them from the plan."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_cell import assert_refused

from furniplan.blueprint import load_assembly
from furniplan.cell import cell_from_dict, cell_to_dict, load_cell
from furniplan.check import cell_speeds, check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.io import plan_from_dict, plan_to_dict
from furniplan.pipeline import Site, plan_path
from furniplan.sim import plan_geometry, validate_plan

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "cells" / "paper.yaml"
SLOW = {"joint_speed_deg_s": [60.0] * 6, "joint_accel_deg_s2": [90.0] * 6, "tool_speed_m_s": 0.3}


def _paper(limits: object) -> dict:
    data = yaml.safe_load(PAPER.read_text())
    data["arms"]["A"]["limits"] = limits
    return data


def test_limits_are_read_recorded_and_read_back() -> None:
    cell = cell_from_dict(_paper(SLOW))
    model = cell.model_of("A")
    np.testing.assert_allclose(model.max_speed_rad_s, np.radians(60.0))
    np.testing.assert_allclose(model.max_accel_rad_s2, np.radians(90.0))
    assert model.max_tool_speed_m_s == 0.3 and not model.has_maker_speeds
    assert cell.model_of("B").has_maker_speeds  # arm B keeps the maker's
    record = cell_to_dict(cell)
    assert "limits" in record["arms"]["A"] and "limits" not in record["arms"]["B"]
    back = cell_from_dict(json.loads(json.dumps(record))).model_of("A")
    np.testing.assert_allclose(back.max_speed_rad_s, model.max_speed_rad_s, rtol=1e-12)
    np.testing.assert_allclose(back.max_accel_rad_s2, model.max_accel_rad_s2, rtol=1e-12)
    assert back.max_tool_speed_m_s == 0.3
    # Without limits, the record is as before: a default plan's plan.json is unchanged.
    assert "limits" not in cell_to_dict(load_cell(PAPER))["arms"]["A"]


MALFORMED = {
    "a speed over the maker's": (
        {"joint_speed_deg_s": [200.0] + [90.0] * 5},
        "arms.A.limits.joint_speed_deg_s", "at most the UR5's: 180, 180",
    ),
    "a speed of 0": (
        {"joint_speed_deg_s": [0.0] * 6}, "arms.A.limits.joint_speed_deg_s", "above 0",
    ),
    "five speeds": ({"joint_speed_deg_s": [90.0] * 5}, "arms.A.limits.joint_speed_deg_s", "short"),
    "a negative acceleration": (
        {"joint_accel_deg_s2": [100.0] * 5 + [-1.0]},
        "arms.A.limits.joint_accel_deg_s2", "above 0",
    ),
    "a tool speed of 0": ({"tool_speed_m_s": 0.0}, "arms.A.limits.tool_speed_m_s", "above 0"),
    "a NaN tool speed": ({"tool_speed_m_s": float("nan")}, "arms.A.limits.tool_speed_m_s", "nan"),
    "an unknown limit": ({"joint_jerk": [1.0] * 6}, "arms.A.limits", "unknown key 'joint_jerk'"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_limits_are_refused_naming_the_field(case: str, tmp_path: Path) -> None:
    limits, field, words = MALFORMED[case]
    assert_refused(_paper(limits), field, words, tmp_path)


@pytest.fixture(scope="module")
def slow_box():
    """The box in the paper's cell with both arms slowed, a cup on each (fixed tools)."""
    data = yaml.safe_load(PAPER.read_text())
    for arm in data["arms"].values():
        arm["limits"] = SLOW
    config = PlanConfig(seed=0, timeout_s=1800.0).with_tools({"A": "suction", "B": "suction"})
    return plan_path(ROOT / "examples" / "box", units="mm", config=config,
                     site=Site(cell_from_dict(data)))  # fmt: skip


def test_a_plan_in_a_slow_cell_keeps_its_limits(slow_box) -> None:
    plan = slow_box.plan
    assert plan.status == "planned"
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan, slow_box.assembly))))
    cell = cell_from_dict(back.cell)
    v_max, a_tip = np.radians(60.0), 0.3
    for arm in cell.arm_names:
        kin = cell.with_tools({a: t for a, t in [(arm, _tool(plan, arm))]}).kinematics(arm)
        for seg in back.segments(arm):
            dt = np.diff(seg.times)[:, None]
            assert np.all(np.abs(np.diff(seg.q, axis=0)) / dt <= v_max * (1 + 1e-9))
            tip = kin.tcp(seg.q)[:, :3, 3]
            speed = np.linalg.norm(np.diff(tip, axis=0), axis=1) / dt[:, 0]
            assert speed.max() <= a_tip * (1 + 1e-9), (arm, seg.kind, speed.max())
    # The checker and the replay check the cell's speeds, read from the plan.
    assert set(cell_speeds(back)) == {"A", "B"}
    assert plan_geometry(back).limits("A").speed == pytest.approx((v_max,) * 6)
    result = check_two_arm_plan(back, load_assembly(ROOT / "examples" / "box", units="mm"))
    assert result.ok, result.problems
    report = validate_plan(back, slow_box.assembly)
    assert report.ok, report.summary()


def _tool(plan, arm: str):
    from furniplan.robot import tool_from_dict

    return tool_from_dict(plan.tools[arm])


def test_cell_check_prints_the_limits_a_cell_sets(tmp_path: Path, capsys) -> None:
    from conftest import run_command

    path = tmp_path / "slow.yaml"
    path.write_text(yaml.safe_dump(_paper(SLOW)))
    assert run_command(["cell", "check", str(path), "--out", str(tmp_path / "c.png")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "limits: joint speeds 60, 60, 60, 60, 60, 60 deg/s" in out, out
    assert "tool tip 0.3 m/s" in out and out.count("limits:") == 1, out
