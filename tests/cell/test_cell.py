"""Cell files (``--cell``): the shipped cells read and round-trip; the paper's cell is
the default one, so it plans the same; malformed cells are refused naming the file and
the field; a plan in the UR10e cell passes the independent checker and MuJoCo."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from conftest import run_command

from furniplan.blueprint import load_assembly
from furniplan.cell import (
    CellFileError,
    cell_from_dict,
    cell_schema,
    cell_to_dict,
    load_cell,
    plan_cell,
)
from furniplan.check import check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.io import plan_from_dict, plan_to_dict, read_plan
from furniplan.pipeline import Site, plan_path
from furniplan.plan import Plan
from furniplan.robot import default_workcell
from furniplan.sim import validate_plan

ROOT = Path(__file__).resolve().parents[2]
CELLS = ROOT / "examples" / "cells"
PAPER, UR10E = CELLS / "paper.yaml", CELLS / "ur10e-table.yaml"


def _same_cell(a, b) -> None:
    assert a.arm_names == b.arm_names
    for n in a.arm_names:
        np.testing.assert_allclose(a.mount(n).T_world_base, b.mount(n).T_world_base, atol=1e-12)
        assert a.model_of(n).name == b.model_of(n).name
        np.testing.assert_array_equal(a.model_of(n).lower_rad, b.model_of(n).lower_rad)
        assert a.payload_of(n) == b.payload_of(n) and a.offer_of(n) == b.offer_of(n)
        assert a.pedestal_of(n) == b.pedestal_of(n)
    assert a.surface == b.surface and a.staging == b.staging
    assert [o.name for o in a.obstacles] == [o.name for o in b.obstacles]


@pytest.mark.parametrize("path", sorted(CELLS.glob("*.yaml")), ids=lambda p: p.name)
def test_a_shipped_cell_follows_the_schema_and_round_trips(path: Path, tmp_path: Path) -> None:
    data = yaml.safe_load(path.read_text())
    jsonschema.validate(data, cell_schema())
    cell = load_cell(path)
    record = cell_to_dict(cell)
    jsonschema.validate(record, cell_schema())
    again = tmp_path / "cell.json"
    again.write_text(json.dumps(record))
    back = load_cell(again)
    _same_cell(cell, back)
    assert cell_to_dict(back) == record


def test_the_paper_cell_is_the_default_cell() -> None:
    paper, default = load_cell(PAPER), default_workcell()
    for n in default.arm_names:  # bit for bit: the same plan follows
        assert np.array_equal(paper.mount(n).T_world_base, default.mount(n).T_world_base)
    _same_cell(paper, default)
    assert cell_to_dict(paper) == cell_to_dict(default)


def test_the_ur10e_cell_has_its_arms_table_and_obstacle() -> None:
    cell = load_cell(UR10E)
    assert cell.arm_models == {"A": "ur10e", "B": "ur10e"}
    assert cell.payload_of("A") == 12.5 and cell.offer_of("B") == (
        "suction:30",
        "suction:20",
        "2f85",
    )
    assert cell.surface.is_table and cell.surface.table_height_m == 0.75
    assert [o.name for o in cell.obstacles] == ["fixture block"]
    # The obstacle is a fixed shape of each arm's collision model.
    assert sum(s.name == "obstacle" for s in cell.collision_model("A").shapes) == 1


def _paper(**arm_a: object) -> dict:
    data = yaml.safe_load(PAPER.read_text())
    data["arms"]["A"].update(arm_a)
    return data


MALFORMED = {
    "unknown model": (_paper(model="ur6"), "arms.A.model", "unknown arm model 'ur6'"),
    "bases inside each other": (
        _paper(base=[-0.45, 0.05, 0.25]),
        "arms.B.base",
        "inside arm A's base",
    ),
    "NaN pose": (_paper(base=[math.nan, 0.0, 0.25]), "arms.A.base[0]", "nan"),
    "NaN yaw": (_paper(yaw_deg=math.inf), "arms.A.yaw_deg", "inf"),
    "tool the arm cannot carry": (
        _paper(payload_kg=0.5, tools=["suction", "2f85"]),
        "arms.A.tools[1]",
        "payload",
    ),
    "unknown tool": (_paper(tools=["vacuum"]), "arms.A.tools[0]", "unknown tool"),
    "unknown key of an arm": (_paper(modle="ur5"), "arms.A", "unknown key 'modle'"),
    "unknown top-level key": ({**_paper(), "robots": {}}, "the file", "unknown key 'robots'"),
    "payload over the maker's": (_paper(payload_kg=9.0), "arms.A.payload_kg", "up to 5.0 kg"),
    "joint limits wider than the maker's": (
        _paper(joint_limits_deg=[[-400, 400]] + [[-90, 90]] * 5),
        "arms.A.joint_limits_deg",
        "within the maker's",
    ),  # fmt: skip
    "pedestal that misses the base": (_paper(pedestal_m=0.4), "arms.A.pedestal_m", "0.250"),
    "one arm": ({"arms": {"A": _paper()["arms"]["A"]}}, "arms", "a cell has two arms"),
    "table without a height": (
        {**_paper(), "surface": {"kind": "table", "outline_m": [[-1, -1], [1, 1]]}},
        "surface.height_m",
        "height_m",
    ),  # fmt: skip
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_a_malformed_cell_is_refused_naming_the_field(case: str, tmp_path: Path) -> None:
    assert_refused(*MALFORMED[case], tmp_path)


def assert_refused(data: dict, field: str, words: str, tmp_path: Path) -> None:
    """The cell file of ``data`` is refused, its message naming ``field`` and saying
    ``words``."""
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(CellFileError) as err:
        load_cell(path)
    text = str(err.value)
    assert text.startswith(f"cell file {path}: {field}:"), text
    assert words.lower() in text.lower(), text


def test_the_cli_refuses_a_malformed_cell_without_a_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(_paper(model="ur6")))
    for argv in (
        ["plan", str(ROOT / "examples" / "box"), "--cell", str(bad)],
        ["batch", str(ROOT / "examples" / "box"), "--out", str(tmp_path / "b"), "--cell", str(bad)],
    ):
        run = subprocess.run(
            [sys.executable, "-m", "furniplan.cli", *argv], capture_output=True, text=True,
            timeout=120,
        )  # fmt: skip
        assert run.returncode == 1, run.stderr
        assert "Traceback" not in run.stderr + run.stdout
        assert f"cell file {bad}: arms.A.model: unknown arm model 'ur6'" in " ".join(
            (run.stderr + run.stdout).split()
        )
    assert run_command(["plan", str(ROOT / "examples" / "box"), "--cell", str(tmp_path)]) == 1


def test_a_part_over_every_arms_payload_is_refused_with_its_mass(tmp_stl_folder) -> None:
    """A 0.6 × 0.4 × 0.1 m slab at 700 kg/m³ weighs 16.8 kg: over a UR5's 5 kg."""
    folder = tmp_stl_folder({"slab": ((0.6, 0.4, 0.1), (0.0, 0.0, 0.05))})
    with pytest.raises(NoPlanPossible) as err:
        plan_path(
            folder, units="m", config=PlanConfig(timeout_s=120.0), site=Site(load_cell(PAPER))
        )
    text = str(err.value)
    assert "part 'slab' weighs 16.80 kg" in text and "arm A 5.00 kg (UR5)" in text, text


def test_a_part_over_every_arms_payload_is_refused_before_any_search(capsys) -> None:
    """No order, grasp or motion lightens a part: the plan command refuses it before
    the sequence and the grasp search spend any time (the table at 3× in the UR10e
    cell: its top weighs 26.8 kg at 350 kg/m³)."""
    code = run_command(["plan", str(ROOT / "examples" / "table"), "--units", "mm", "--scale", "3",
                        "--density", "350", "--cell", str(UR10E), "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and "over every arm's payload" in out["reason"], out["reason"]
    assert out["phase_s"]["sequence"] == 0.0 and out["phase_s"]["grasps"] == 0.0


def test_an_old_plan_reads_in_the_paper_cell() -> None:
    """Plans without a recorded cell (before 2.3) are in the paper's cell."""
    cell = default_workcell()
    bases = {a: cell.mount(a).T_world_base for a in cell.arm_names}
    back = plan_cell(Plan("planned", "x", "x", "ur5", bases, None))
    assert back is not None
    _same_cell(back, cell)


@pytest.fixture(scope="module")
def ur10e_box():
    """The box planned in the UR10e cell (the box: the smallest example), a cup on each
    arm (what ``--tool auto`` picks there; fixed, the test takes a fifth of the time)."""
    config = PlanConfig(seed=0, timeout_s=1800.0).with_tools({"A": "suction", "B": "suction"})
    outcome = plan_path(
        ROOT / "examples" / "box", units="mm", config=config, site=Site(load_cell(UR10E))
    )
    return outcome


def test_a_plan_in_the_ur10e_cell_records_it_and_passes_the_checker(ur10e_box) -> None:
    plan, assembly = ur10e_box.plan, ur10e_box.assembly
    assert plan.status == "planned" and {s.part for s in plan.steps} == set(assembly.names)
    data = json.loads(json.dumps(plan_to_dict(plan, assembly)))
    assert data["workcell"]["arm_models"] == {"A": "ur10e", "B": "ur10e"}
    assert data["workcell"]["cell"]["name"] == "ur10e-table"
    back = plan_from_dict(data)
    _same_cell(plan_cell(back), load_cell(UR10E))
    result = check_two_arm_plan(plan, load_assembly(ROOT / "examples" / "box", units="mm"))
    assert result.ok, result.problems


def test_a_plan_in_the_ur10e_cell_replays_clean_in_mujoco(ur10e_box, tmp_path: Path) -> None:
    plan = ur10e_box.plan
    report = validate_plan(plan, ur10e_box.assembly)
    assert report.ok, report.summary()
    # The exports name each arm's model and carry the table and the obstacle.
    from furniplan.io import export_plan

    export_plan(plan, "urscript", tmp_path / "ur", assembly=ur10e_box.assembly)
    head = (tmp_path / "ur" / "arm_A.script").read_text()[:2000]
    assert "# arm model: UR10E" in head
    export_plan(plan, "mjcf", tmp_path / "mj", assembly=ur10e_box.assembly)
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(tmp_path / "mj" / "scene.xml"))
    assert model.ngeom > 0
    assert "UR10E" in (tmp_path / "mj" / "scene.xml").read_text()[:1000]


@pytest.mark.slow
def test_the_paper_cell_plans_the_table_as_no_cell_does(tmp_path: Path) -> None:
    """plan.json of examples/table with --cell examples/cells/paper.yaml and without:
    the same bytes, but the measured times."""
    outs = []
    for extra in ([], ["--cell", str(PAPER)]):
        out = tmp_path / f"out{len(outs)}"
        argv = ["plan", str(ROOT / "examples" / "table"), "--units", "mm", "--out", str(out)]
        assert run_command(argv + extra + ["--quiet"]) == 0
        outs.append(read_plan(out / "plan.json"))
    a, b = (plan_to_dict(p) for p in outs)
    for d in (a, b):
        d["stats"] = {k: v for k, v in d["stats"].items() if not k.endswith("_s")}
        d["disassembly"]["stats"].pop("time_s")
    assert a == b
    assert plan_cell(outs[1]) is not None and cell_from_dict(b["workcell"]["cell"]).name == "paper"


def test_cell_check_says_what_the_cell_holds_and_draws_it(tmp_path: Path, capsys) -> None:
    png = tmp_path / "cell.png"
    assert run_command(["cell", "check", str(UR10E), "--out", str(png)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "OK, cell 'ur10e-table'" in out and "arm A: UR10E at (0.800, 0.000, 0.000) m" in out
    assert "a table 0.75 m high" in out and "obstacles: 1" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_paper(base=[0.5, 0.0, -0.1])))
    assert run_command(["cell", "check", str(bad)]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert f"cell file {bad}: arms.A.base[2]: -0.1 m: the base is below the work surface" in err


def test_narrower_joint_limits_bound_the_planner_and_the_replay() -> None:
    limits = [[-90, 90], [-180, 0], [-170, 170], [-360, 360], [-360, 360], [-360, 360]]
    data = _paper(joint_limits_deg=limits)
    cell = cell_from_dict(data)
    lower = np.radians([lo for lo, _ in limits])
    np.testing.assert_allclose(cell.kinematics("A").model.lower_rad, lower)
    assert cell.kinematics("B").model.has_maker_limits
    # The IK keeps to them: every solution of a reachable pose is within them.
    T = cell.kinematics("A").tcp(np.array([0.3, -1.2, 1.0, -1.4, -1.57, 0.0]))
    solutions = cell.kinematics("A").ik(T)
    assert solutions and all(cell.kinematics("A").model.within_limits(s.q) for s in solutions)
    assert len(solutions) < len(load_cell(PAPER).kinematics("A").ik(T))
    # The replay checks the same limits, read from the plan's record of the cell.
    from furniplan.robot import cell_to_dict
    from furniplan.sim import plan_geometry

    bases = {a: cell.mount(a).T_world_base for a in cell.arm_names}
    plan = Plan("planned", "x", "x", "ur5", bases, None, cell=cell_to_dict(cell))
    geometry = plan_geometry(plan)
    np.testing.assert_allclose(geometry.limits("A").lower, lower)
    assert geometry.limits("B").lower[2] == -np.pi


def test_on_a_narrow_table_parts_wait_overhanging_its_edge_and_stand_there(tmp_path) -> None:
    """The paper's arms on a table 0.8 m deep: the box's panels find no room wholly on
    its top beside the assembly; they wait overhanging the edge, and the plan passes
    the checker and MuJoCo, each staged part tilted about the table's edge."""
    cell = yaml.safe_load(PAPER.read_text())
    cell["surface"] = {"kind": "table", "height_m": 0.75, "outline_m": [[-1.2, -0.4], [1.2, 0.4]]}
    (tmp_path / "narrow.yaml").write_text(yaml.safe_dump(cell))
    config = PlanConfig(seed=0, timeout_s=1800.0).with_tools({"A": "suction", "B": "suction"})
    outcome = plan_path(
        ROOT / "examples" / "box",
        units="mm",
        config=config,
        site=Site(load_cell(tmp_path / "narrow.yaml")),
    )
    plan, assembly = outcome.plan, outcome.assembly
    assert plan.status == "planned", plan.reason
    overhanging = 0
    for step in plan.steps:
        T = np.asarray(step.T_world_staged)
        world = assembly.part(step.part).mesh.vertices @ T[:3, :3].T + T[:3, 3]
        overhanging += bool(np.abs(world[:, 1]).max() > 0.4)
        assert abs(T[1, 3]) <= 0.4 - 0.1 + 1e-9  # its centre of mass over the top
    assert overhanging
    result = check_two_arm_plan(plan, load_assembly(ROOT / "examples" / "box", units="mm"))
    assert result.ok, result.problems
    report = validate_plan(plan, assembly, physics=True)
    assert report.ok and not report.staged_falls, report.summary()
