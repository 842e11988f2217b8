"""Tool changers in a cell file (``arms.X.tool_changer``): the shipped UR5e cell reads
and round-trips, its stands' tools join each arm's offer; a stand out of reach, a tool
the arm cannot carry and the other malformed changers are refused naming the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from furniplan.cell import cell_from_dict, cell_to_dict, load_cell
from furniplan.cell.file import CellFileError
from furniplan.robot.kinematics import ArmKinematics

ROOT = Path(__file__).resolve().parents[1]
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
    "a stand behind the shoulder's reach from above": (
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
    data, field, words = MALFORMED[case]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(CellFileError) as err:
        load_cell(path)
    text = str(err.value)
    assert text.startswith(f"cell file {path}: {field}:"), text
    assert words.lower() in text.lower(), text
