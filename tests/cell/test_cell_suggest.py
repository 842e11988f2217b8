"""``furniplan cell suggest``: the grid search over base poses (``cell/suggest.py``)
on the example box and on the example table scaled up until two UR5 no longer reach
it; the cell file it writes; its refusals."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from conftest import run_command

from furniplan.blueprint import load_assembly
from furniplan.cell import (
    candidate_cell,
    cell_schema,
    distance_outside,
    load_cell,
    suggest_bases,
    targets_of,
)
from furniplan.cell.work_reach import work_reach

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "examples" / "box"
TABLE = ROOT / "examples" / "table"


@pytest.fixture(scope="module")
def table_x(tmp_path_factory):
    """The example table scaled by a factor, as a folder of STL files in metres."""
    table = load_assembly(TABLE, units="mm")

    def scaled(factor: float) -> Path:
        folder = tmp_path_factory.mktemp(f"table_x{factor:g}")
        for part in table.parts:
            part.world_mesh.copy().apply_scale(factor).export(folder / f"{part.name}.stl")
        return folder

    return scaled


def test_the_box_gets_bases_both_ur5_reach_it_from_and_a_valid_cell_file(tmp_path, capsys):
    out = tmp_path / "box-cell.yaml"
    code = run_command(["cell", "suggest", str(BOX), "--units", "mm", "--arm", "ur5",
                        "--out", str(out)])  # fmt: skip
    text = " ".join(capsys.readouterr().out.split())
    assert code == 0, text
    assert "box: 6 parts, 8 staging spots" in text and "6 of 6" in text
    assert "best: bases at (±" in text and f"wrote {out}" in text
    data = yaml.safe_load(out.read_text())
    jsonschema.validate(data, cell_schema())
    cell = load_cell(out)
    assert [cell.model_of(a).name for a in cell.arm_names] == ["ur5", "ur5"]
    # What inspect says of the suggested cell agrees: both arms reach every part.
    report = work_reach(load_assembly(BOX, units="mm"), cell)
    assert all(p.arms == ("A", "B") for p in report.parts)


def test_the_search_is_deterministic_and_ranks_by_score():
    targets = targets_of(load_assembly(BOX, units="mm"))
    first, again = suggest_bases(targets, "ur5"), suggest_bases(targets, "ur5")
    assert first == again and first.works and len(first.best) == 5
    scores = [s.score for s in first.best]
    assert scores == sorted(scores, reverse=True)
    assert first.best[0].parts == first.parts == 6 and first.spots == 8


def test_a_json_out_file_is_a_cell_file_too(tmp_path, capsys):
    out = tmp_path / "cell.json"
    assert run_command(["cell", "suggest", str(BOX), "--units", "mm", "--arm", "ur10e",
                        "--out", str(out)]) == 0  # fmt: skip
    jsonschema.validate(json.loads(out.read_text()), cell_schema())
    assert load_cell(out).model_of("B").name == "ur10e"


def test_a_table_too_big_for_ur5_names_the_models_that_would_reach_it(table_x, tmp_path, capsys):
    out = tmp_path / "cell.yaml"
    folder = table_x(2.0)
    code = run_command(["cell", "suggest", str(folder), "--units", "m", "--arm", "ur5",
                        "--out", str(out)])  # fmt: skip
    captured = capsys.readouterr()
    err = " ".join(captured.err.split())
    assert code == 2, err
    assert (
        "no base pose of two UR5 reaches all 9 parts with both arms; these would: two UR10 at"
        in err
    )
    assert not out.exists()  # nothing written for a cell that does not work
    # The UR10 pose it names reaches every part with both arms.
    match = re.search(r"two UR10 at \(±(\d\.\d\d), 0, (\d\.\d\d)\) m", err)
    assert match, err
    d, h = float(match[1]), float(match[2])
    report = work_reach(load_assembly(folder, units="m"), candidate_cell("ur10", d, h))
    assert all(p.arms == ("A", "B") for p in report.parts)


def test_a_table_too_big_for_every_model_says_so(table_x, capsys):
    code = run_command(["cell", "suggest", str(table_x(3.0)), "--units", "m", "--arm", "ur5"])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 2 and "and no UR model's does" in err, err


def test_a_footprint_without_room_for_the_bases_is_refused(capsys):
    # Millimetres read as centimetres: a table 4.5 m long.
    code = run_command(["cell", "suggest", str(TABLE), "--units", "cm", "--arm", "ur5"])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 1 and "its footprint leaves no room for two UR5 bases" in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--arm", "ur6"], "unknown arm model 'ur6'; valid arm models: ur3, ur3e"),
        (["--arm", "ur5", "--out", "cell.txt"], "a cell file is named .yaml, .yml or .json"),
        (["--arm", "ur5", "--out", "no/such/folder/cell.yaml"], "no folder no/such/folder"),
        ([], "the following arguments are required: --arm"),
    ],
)
def test_bad_options_are_refused_with_exit_1(args, words, capsys):
    code = run_command(["cell", "suggest", str(BOX), "--units", "mm", *args])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 1 and words in err, err
    assert "Traceback" not in err


def test_a_missing_blueprint_is_refused_with_exit_1(tmp_path, capsys):
    code = run_command(["cell", "suggest", str(tmp_path / "nothing"), "--arm", "ur5"])
    err = capsys.readouterr().err
    assert code == 1 and "nothing" in err and "Traceback" not in err


def test_outside_measures_the_distance_to_a_convex_footprint():
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    assert distance_outside(square, np.array([3.0, 0.0])) == pytest.approx(2.0)
    assert distance_outside(square, np.array([2.0, 2.0])) == pytest.approx(np.sqrt(2.0))
    assert distance_outside(square, np.array([0.5, 0.0])) == pytest.approx(-0.5)


def test_the_help_lists_every_arm_model(capsys):
    from furniplan.robot import ARM_NAMES

    assert run_command(["cell", "suggest", "--help"]) == 0
    assert " ".join(ARM_NAMES) in " ".join(capsys.readouterr().out.split())


def test_the_table_at_twice_its_size_plans_from_the_bases_suggested(tmp_path, capsys):
    """``cell suggest --scale 2`` for two UR10e; the table at that size, of hollow-core
    board, then plans in the cell it wrote, and the independent checker passes it."""
    from furniplan import deadline
    from furniplan.check import check_plan_file

    cell, out = tmp_path / "cell.yaml", tmp_path / "plan"
    scaled = ["--units", "mm", "--scale", "2"]
    assert run_command(["cell", "suggest", str(TABLE), *scaled, "--arm", "ur10e",
                        "--out", str(cell)]) == 0  # fmt: skip
    assert yaml.safe_load(cell.read_text())["arms"]["A"]["model"] == "ur10e"
    argv = ["plan", str(TABLE), *scaled, "--density", "350", "--cell", str(cell), "--quiet"]
    try:
        assert run_command([*argv, "--out", str(out)]) == 0
    finally:
        deadline.stop()
    plan = json.loads((out / "plan.json").read_text())
    assert plan["scale"]["factor"] == 2.0 and plan["workcell"]["arm_models"]["A"] == "ur10e"
    assert check_plan_file(out / "plan.json").ok
