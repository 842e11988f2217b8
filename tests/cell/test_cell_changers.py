"""Tool changers in a cell file (``arms.X.tool_changer``): the shipped UR5e cell reads
and round-trips, its stands' tools join each arm's offer; a stand out of reach, a tool
the arm cannot carry and the other malformed changers are refused naming the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_cell import assert_refused

from furniplan.cell import CellFileError, cell_from_dict, cell_to_dict, load_cell
from furniplan.robot import ArmKinematics

ROOT = Path(__file__).resolve().parents[2]
CHANGERS = ROOT / "examples" / "cells" / "ur5e-changers.yaml"


def test_the_changer_cell_gives_each_arm_its_stand_and_the_same_tools() -> None:
    cell = load_cell(CHANGERS)
    assert cell.arm_models == {"A": "ur5e", "B": "ur5e"}
    for arm in cell.arm_names:
        changer = cell.changer_of(arm)
        assert changer is not None and changer.change_s == 8.0
        assert changer.tools == ("suction:30", "suction:20", "2f85")
        assert cell.offer_of(arm) == changer.tools and cell.own_offer_of(arm) is None
        # The flange docks pointing down, and the arm's own IK reaches the dock.
        T = changer.T_world_dock
        np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)
        kin = ArmKinematics(cell.model_of(arm), cell.mount(arm).T_world_base, np.eye(4))
        assert kin.ik(T)
    back = cell_from_dict(json.loads(json.dumps(cell_to_dict(cell))))
    for arm in cell.arm_names:
        a, b = cell.changer_of(arm), back.changer_of(arm)
        assert a is not None and b is not None and a.tools == b.tools
        np.testing.assert_allclose(a.T_world_dock, b.T_world_dock, atol=1e-12)
    assert cell_to_dict(back) == cell_to_dict(cell)
    # Format 1.1 says it has changers; a cell without the new fields stays 1.0.
    assert cell_to_dict(cell)["format_version"] == "1.1"
    assert (
        cell_to_dict(load_cell(ROOT / "examples" / "cells" / "paper.yaml"))["format_version"]
        == "1.0"
    )


def test_a_changer_adds_its_tools_after_the_arms_own() -> None:
    data = yaml.safe_load(CHANGERS.read_text())
    data["arms"]["A"]["tools"] = ["2f85"]
    cell = cell_from_dict(data)
    assert cell.offer_of("A") == ("2f85", "suction:30", "suction:20")
    assert cell_to_dict(cell)["arms"]["A"]["tools"] == ["2f85"]  # the record keeps them apart


def _changed(**changer: object) -> dict:
    data = yaml.safe_load(CHANGERS.read_text())
    data["arms"]["A"]["tool_changer"].update(changer)
    return data


MALFORMED = {
    "a stand out of reach": (
        _changed(stand_m=[2.0, 0.0, 0.35]), "arms.A.tool_changer.stand_m", "out of reach",
    ),
    "a stand too high above the arm": (
        _changed(stand_m=[0.5, 0.0, 1.5]), "arms.A.tool_changer.stand_m", "out of reach",
    ),
    "a tool the arm cannot carry": (
        {**_changed(), "arms": {**_changed()["arms"], "A": {
            **_changed()["arms"]["A"], "payload_kg": 0.5}}},
        "arms.A.tool_changer.tools[2]", "payload",
    ),
    "an unknown tool": (_changed(tools=["vacuum"]), "arms.A.tool_changer.tools[0]", "unknown tool"),
    "a tool twice": (
        _changed(tools=["2f85", "2f85"]), "arms.A.tool_changer.tools[1]", "on offer twice",
    ),
    "no time for a change": (_changed(change_s=0.0), "arms.A.tool_changer.change_s", "some time"),
    "tools hanging below the surface": (
        _changed(stand_m=[0.85, 0.0, 0.1]), "arms.A.tool_changer.stand_m[2]", "below the work",
    ),
    "no tools": (_changed(tools=[]), "arms.A.tool_changer.tools", "non-empty"),
    "an unknown key": (_changed(speed=1), "arms.A.tool_changer", "unknown key 'speed'"),
    "a NaN stand": (
        _changed(stand_m=[float("nan"), 0.0, 0.35]), "arms.A.tool_changer.stand_m[0]", "nan",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_a_malformed_changer_is_refused_naming_the_field(case: str, tmp_path: Path) -> None:
    assert_refused(*MALFORMED[case], tmp_path)


def test_each_arm_reaches_its_dock_with_every_tool_on_its_stand() -> None:
    from furniplan.cell.dock_routes import dock_routes
    from furniplan.motion import path_states
    from furniplan.robot import HOME_Q, make_tool
    from furniplan.two_arm import ArmScene, CheckSettings, Counters, Layout

    cell = load_cell(CHANGERS)
    routes = dock_routes(cell)
    assert [(r.arm, r.tool) for r in routes] == [
        (a, t) for a in ("A", "B") for t in ("suction:30", "suction:20", "2f85")
    ]
    for route in routes:
        changer = cell.changer_of(route.arm)
        assert changer is not None
        kin = ArmKinematics(cell.model_of(route.arm), cell.mount(route.arm).T_world_base,
                            np.eye(4))  # fmt: skip
        np.testing.assert_allclose(route.q[0], HOME_Q)
        np.testing.assert_allclose(kin.flange(route.q[-1]), changer.T_world_dock, atol=1e-6)
        # Free on the real shapes (the exact checks, pair by pair), at a 1 mm step.
        other = "B" if route.arm == "A" else "A"
        carrying = cell.with_tools({route.arm: make_tool(route.tool)})
        scene = ArmScene(carrying.collision_model(route.arm), carrying.collision_model(other),
                         {}, Layout(HOME_Q, {}),
                         CheckSettings(Counters(), "test", validity="exact"))  # fmt: skip
        assert scene.first_invalid(path_states(route.q, 1e-3)) < 0
        assert route.duration_s > 0.0


def test_a_dock_the_arm_cannot_get_to_is_refused_naming_the_field() -> None:
    from furniplan.cell.dock_routes import dock_routes

    data = yaml.safe_load(CHANGERS.read_text())
    # A box where the tools hang at the dock: every tool there would be inside it.
    data["obstacles"][0] = {"name": "crate", "centre_m": [0.95, 0.0, 0.2], "size_m": [0.3] * 3}
    cell = cell_from_dict(data, source="cell file c.yaml")
    with pytest.raises(CellFileError) as err:
        dock_routes(cell, source="cell file c.yaml")
    text = str(err.value)
    assert text.startswith("cell file c.yaml: arms.A.tool_changer.stand_m: the arm finds no "
                           "collision-free way to its dock with tools[0]"), text  # fmt: skip


def test_cell_check_prints_the_changers_and_their_routes(tmp_path: Path, capsys) -> None:
    from conftest import run_command

    png = tmp_path / "cell.png"
    assert run_command(["cell", "check", str(CHANGERS), "--out", str(png)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "tool changer: docks at (0.950, 0.000, 0.350) m, 8 s a change" in out, out
    assert "arm B reaches its dock with 2f85:" in out and "collision-free" in out, out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def ur5e_box():
    """The box planned in the UR5e changer cell, a cup on each arm (fixed tools)."""
    from furniplan.config import PlanConfig
    from furniplan.pipeline import Site, plan_path

    config = PlanConfig(seed=0, timeout_s=1800.0).with_tools({"A": "suction", "B": "suction"})
    return plan_path(ROOT / "examples" / "box", units="mm", config=config,
                     site=Site(load_cell(CHANGERS)))  # fmt: skip


def test_a_plan_in_the_changer_cell_records_it_and_passes_both_checks(ur5e_box) -> None:
    from furniplan.blueprint import load_assembly
    from furniplan.cell import plan_cell
    from furniplan.check import check_two_arm_plan
    from furniplan.io import plan_from_dict, plan_to_dict
    from furniplan.sim import validate_plan

    plan = ur5e_box.plan
    assert plan.status == "planned"
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan, ur5e_box.assembly))))
    cell = plan_cell(back)
    assert cell is not None and cell.arm_models == {"A": "ur5e", "B": "ur5e"}
    changer = cell.changer_of("A")
    assert changer is not None and changer.tools == ("suction:30", "suction:20", "2f85")
    # The checker's own UR5e (its DH chain checked against ur_analytic_ik's at each use).
    result = check_two_arm_plan(back, load_assembly(ROOT / "examples" / "box", units="mm"))
    assert result.ok, result.problems
    report = validate_plan(back, ur5e_box.assembly)
    assert report.ok, report.summary()
