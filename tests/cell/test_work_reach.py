"""``furniplan inspect``'s reach report (``cell/work_reach.py``): per part the arms
that reach it at its final pose, per arm the work area against its reach, in the
paper's cell, in a cell whose bases stand too far apart and in a cell with staging
regions; a cell it cannot use is refused before any work."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import run_command
from test_reach_models import ur5_cell

from furniplan.blueprint import load_assembly
from furniplan.cell import load_cell, reach_cell, reach_dict
from furniplan.cell.work_reach import work_reach
from furniplan.robot import default_workcell

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "examples" / "box"
UR10E = ROOT / "examples" / "cells" / "ur10e-table.yaml"


@pytest.fixture(scope="module")
def box():
    return load_assembly(BOX, units="mm")


def test_in_the_paper_cell_both_arms_reach_every_part_of_the_box(box):
    report = work_reach(box, default_workcell())
    assert report.cell == "paper"
    assert [p.name for p in report.parts] == list(box.names)
    for p in report.parts:
        assert p.arms == ("A", "B") and p.faces > 0
        assert all(v < 0.0 for _, v in p.beyond_m)
    for a in report.arms:
        assert a.model == "ur5" and a.farthest_m < a.reach_m and a.regions == ()
        # The surface radius: a point that far from the base's axis, at z = 0, lies on
        # the reach sphere.
        base = default_workcell().mount(a.arm).T_world_base[:3, 3]
        edge = np.array([base[0], base[1] + a.surface_radius_m, 0.0])
        shoulder = default_workcell().shoulder_centre(a.arm)
        assert np.linalg.norm(edge - shoulder) == pytest.approx(a.reach_m, abs=1e-9)


def test_bases_too_far_apart_reach_no_part_and_say_by_how_much(box, tmp_path):
    cell = load_cell(ur5_cell(tmp_path, 1.3))
    report = work_reach(box, cell)
    assert all(p.arms == () for p in report.parts)
    bottom = next(p for p in report.parts if p.name == "bottom")
    # The planner's refusal for the same cell: bottom's nearest point 1.16 m from the
    # shoulder, 1.05 m of reach.
    assert dict(bottom.beyond_m)["A"] == pytest.approx(1.16 - 1.05, abs=0.01)
    assert all(a.farthest_m > a.reach_m for a in report.arms)


def test_an_arm_reaches_a_part_only_within_its_reach_sphere(box, tmp_path):
    for x in (0.7, 1.0, 1.2):
        for p in work_reach(box, load_cell(ur5_cell(tmp_path, x))).parts:
            beyond = dict(p.beyond_m)
            assert all(beyond[a] <= 1e-9 for a in p.arms), (x, p)


def test_staging_regions_are_measured_from_the_shoulder(box, tmp_path):
    data = yaml.safe_load(UR10E.read_text())
    data["staging"] = [[[0.3, -0.9], [1.3, -0.4]], [[-1.3, 0.4], [-0.3, 0.9]]]
    path = tmp_path / "staged.yaml"
    path.write_text(yaml.safe_dump(data))
    cell = load_cell(path)
    report = work_reach(box, cell)
    for a in report.arms:
        shoulder = cell.shoulder_centre(a.arm)
        assert a.tool == "suction:30"  # the first tool the cell offers
        for (x0, y0, x1, y1), nearest, farthest in a.regions:
            gx, gy = np.meshgrid(np.linspace(x0, x1, 101), np.linspace(y0, y1, 101))
            pts = np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]
            d = np.linalg.norm(pts - shoulder, axis=1)
            assert nearest == pytest.approx(d.min(), abs=1e-3)
            assert farthest == pytest.approx(d.max(), abs=1e-9)
    record = reach_dict(report)
    assert json.loads(json.dumps(record)) == record
    assert len(record["arms"][0]["staging_regions"]) == 2


def test_reach_cell_puts_the_first_tool_on_offer_on_each_arm():
    cell = reach_cell(load_cell(UR10E))
    assert cell.tool_of("A").spec == "suction:30"
    paper = reach_cell(default_workcell())
    assert paper.tool_of("A").spec == default_workcell().tool_of("A").spec


def test_inspect_prints_the_reach_and_json_holds_it(tmp_path, capsys):
    cell = ur5_cell(tmp_path, 1.3)
    assert run_command(["inspect", str(BOX), "--units", "mm", "--cell", str(cell)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "reach in cell 'ur5-1.3'" in out and "neither" in out and "m short" in out
    assert "arm A (UR5, suction:30): TCP reach 1.05 m from the shoulder" in out
    assert "beyond it" in out
    assert run_command(["inspect", str(BOX), "--units", "mm", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["reach"]["cell"] == "paper"
    assert all(p["arms"] == ["A", "B"] for p in report["reach"]["parts"])
    assert math.isclose(report["reach"]["arms"][0]["reach_m"], 1.05, abs_tol=0.01)


def test_inspect_refuses_a_bad_cell_before_loading(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "arms:\n  A: {model: ur6, base: [0.5, 0, 0.25]}\n  B: {model: ur5, base: [-0.5, 0, 0.25]}\n"
    )
    assert run_command(["inspect", str(BOX), "--units", "mm", "--cell", str(bad)]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert f"cell file {bad}: arms.A.model: unknown arm model 'ur6'" in err
    assert "Traceback" not in err
    missing = tmp_path / "none.yaml"
    assert run_command(["inspect", str(BOX), "--cell", str(missing)]) == 1
    assert "no such file" in capsys.readouterr().err
