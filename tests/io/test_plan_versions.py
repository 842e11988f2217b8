"""Plans of older format versions read as the current one.

The fixture is plan.json exactly as furniplan 2.0 wrote it for the shipped box,
planned turned onto its side (its sources named relative to the repository): its
meshes were turned with the assembly, so its grasps and part poses are in the
old part frame. Files of every older version are also made from a plan of the
shipped box the way their writers wrote them (``old_plans.as_written_by``).
"""

from __future__ import annotations

import copy
import json
import lzma
from pathlib import Path

import numpy as np
import pytest
from old_plans import as_written_by

from furniplan.blueprint import UNIT_SCALES_M, load_assembly
from furniplan.check import check_two_arm_plan
from furniplan.cli import ExitCode, main
from furniplan.io import (
    UNRECORDED,
    load_plan_and_assembly,
    plan_from_dict,
    plan_id_of,
    plan_to_dict,
    read_plan,
    validate_plan_json,
    write_plan,
)
from furniplan.pipeline import plan_path, sequence_path
from furniplan.plan import PLAN_FORMAT_VERSION
from furniplan.robot import default_workcell

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"


@pytest.fixture(scope="module")
def old_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("old") / "plan.json"
    path.write_bytes(lzma.decompress(FIXTURE.read_bytes()))
    return path


def _pose(rows) -> np.ndarray:
    return np.asarray(rows, dtype=float)


def test_the_fixture_is_an_old_frame_plan_of_a_turned_assembly(old_file):
    raw = json.loads(old_file.read_text())
    assert raw["format_version"] == "2.0"
    R = _pose(raw["disassembly"]["T_world_assembly"])[:3, :3]
    assert np.abs(R - np.eye(3)).max() > 0.5  # turned
    for part in raw["parts"]:  # the old frame: world axes at the final pose
        np.testing.assert_allclose(_pose(part["T_world_final"])[:3, :3], np.eye(3), atol=1e-12)


def test_a_2_0_plan_keeps_every_tool_pose_in_the_world(old_file):
    """Read into body frames, each grasp and staged pose puts the tool and the part
    where the file put them: only the part frame they are written in changes."""
    raw = json.loads(old_file.read_text())
    plan = read_plan(old_file)
    T_plan = _pose(raw["disassembly"]["T_world_assembly"])
    box = load_assembly(ROOT / "examples" / "box")
    finals = {p["name"]: _pose(p["T_world_final"]) for p in raw["parts"]}
    for old, step in zip(raw["steps"], plan.steps, strict=True):
        part = box.part(step.part)
        final = plan.disassembly.final_pose(step.part)
        np.testing.assert_allclose(final, T_plan @ part.T_world_part, atol=1e-9)
        old_tcp = finals[step.part] @ _pose(old["grasp"]["T_part_tcp"])
        np.testing.assert_allclose(final @ step.grasp.T_part_tcp, old_tcp, atol=1e-9)
        # The staged part: the same world points, the old mesh being the turned body.
        turned = part.world_axes_vertices @ T_plan[:3, :3].T
        staged_old = turned @ _pose(old["T_world_staged"])[:3, :3].T
        staged_new = part.world_axes_vertices @ step.T_world_staged[:3, :3].T
        np.testing.assert_allclose(staged_new, staged_old, atol=1e-9)


def test_a_2_0_plan_of_a_turned_assembly_checks_and_validates(old_file):
    plan = read_plan(old_file)
    box = load_assembly(ROOT / "examples" / "box")
    tool = default_workcell().tool
    result = check_two_arm_plan(
        plan, box, tool_length_m=tool.length_m, cup_diameter_m=tool.cup_diameter_m
    )
    assert result.ok, result.problems
    code = main(["validate", str(old_file), "--blueprint", str(ROOT / "examples" / "box")])
    assert code == ExitCode.OK


def test_a_2_0_plan_rewritten_is_current_and_reads_back_the_same(old_file):
    plan = read_plan(old_file)
    data = plan_to_dict(plan)
    assert data["format_version"] == PLAN_FORMAT_VERSION and "body" in data["frames"]["part"]
    again = plan_from_dict(json.loads(json.dumps(data)))
    for a, b in zip(plan.steps, again.steps, strict=True):
        np.testing.assert_array_equal(a.grasp.T_part_tcp, b.grasp.T_part_tcp)
        np.testing.assert_array_equal(a.T_world_staged, b.T_world_staged)


# ---- every older version, written from a real plan of the shipped box ---------------

OLD_VERSIONS = ("1.0", "2.0", "2.1", "2.2", "2.3", "3.0", "3.1")


@pytest.fixture(scope="module")
def box_outcome():
    """The shipped box planned with both arms."""
    outcome = plan_path(ROOT / "examples" / "box", units="mm")
    assert outcome.plan.status == "planned"
    return outcome


@pytest.fixture(scope="module")
def box_plan(box_outcome) -> dict:
    """That plan as a 3.0 dict, with its parts."""
    return plan_to_dict(box_outcome.plan, box_outcome.assembly)


def _recoverable(current: dict, version: str) -> dict:
    """What a file of ``version`` written from ``current`` still tells, as 3.0 writes it:
    the records that version did not have fall back to what readers assume."""
    d = copy.deepcopy(current)
    del d["plan_id"]
    v = tuple(int(x) for x in version.split("."))
    if v < (2, 3):
        del d["workcell"]["cell"]  # the paper's cell, which the box was planned in
    if v < (2, 2):
        d["tool_choice"] = None
        for st in d["steps"]:
            st.pop("staged_tip_deg", None)
            st["fasten"] = ""
            if st["hold_arm"] is None:
                st["unheld"] = UNRECORDED
    return d


def _without_id(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "plan_id"}


def test_the_meshes_are_read_again_in_the_recorded_scale(box_plan, tmp_path):
    d = {k: v for k, v in box_plan.items() if k != "blueprint"}  # the scale alone says
    path = tmp_path / "plan.json"
    for units in ("mm", "cm"):
        for factor in (1.0, 2.0):
            d["scale"] = {"units_in_file": units, "m_per_unit": UNIT_SCALES_M[units]}
            d["scale"]["factor"] = factor
            path.write_text(json.dumps(d))
            plan, assembly = load_plan_and_assembly(path)
            assert plan.blueprint_units == assembly.units == units
            assert plan.blueprint_scale == assembly.scale == factor
            assert assembly.T_world_cad[0, 0] == pytest.approx(UNIT_SCALES_M[units] * factor)


def test_the_box_plan_grips_with_grip_and_ungrip(box_plan):
    kinds = {e["kind"] for e in box_plan["events"]}
    assert kinds == {"grip", "ungrip", "hold", "release"}
    assert box_plan["format_version"] == "3.2" == PLAN_FORMAT_VERSION
    assert box_plan["scale"] == {"units_in_file": "mm", "m_per_unit": 0.001, "factor": 1.0}
    assert box_plan["density_kg_m3"] == 700.0


@pytest.mark.parametrize("version", OLD_VERSIONS)
def test_an_old_file_reads_as_the_plan_it_recorded(box_outcome, box_plan, version):
    """Read, an old file gives back every record it held: the events under their 3.0
    names, the scale from its blueprint record, the holders of files before 2.2 from
    their events, the size of its files and 700 kg/m³ before 3.1."""
    old = as_written_by(version, box_plan)
    grips = {"grip", "ungrip"} if version >= "3.0" else {"suction_on", "suction_off"}
    assert {e["kind"] for e in old["events"]} == grips | {"hold", "release"}
    validate_plan_json(old)
    again = plan_to_dict(plan_from_dict(old), box_outcome.assembly)
    assert _without_id(again) == _recoverable(box_plan, version)


@pytest.mark.parametrize("version", OLD_VERSIONS)
def test_an_old_file_written_as_3_2_reads_back_the_same(box_outcome, box_plan, version, tmp_path):
    old_file = tmp_path / "old.json"
    old_file.write_text(json.dumps(as_written_by(version, box_plan)))
    plan = read_plan(old_file)
    new_file = write_plan(plan, tmp_path / "new.json", box_outcome.assembly)
    raw = json.loads(new_file.read_text())
    assert raw["format_version"] == "3.2" and raw["plan_id"] == plan_id_of(raw)
    back = read_plan(new_file)
    assert plan_to_dict(back) == plan_to_dict(plan)
    assert [e.kind for e in back.events] == [e.kind for e in plan.events]
    assert {e.kind for e in back.events} == {"grip", "ungrip", "hold", "release"}


def test_the_old_frame_writer_gives_the_real_2_0_file_back(old_file):
    """The turned box of the real 2.0 file, read and written as 2.0 again, has the
    file's own numbers: these old files are made as furniplan 2.0 made them."""
    raw = json.loads(old_file.read_text())
    again = as_written_by("2.0", plan_to_dict(read_plan(old_file)))
    assert again["events"] == raw["events"]
    for a, b in zip(again["steps"], raw["steps"], strict=True):
        np.testing.assert_allclose(a["grasp"]["T_part_tcp"], b["grasp"]["T_part_tcp"], atol=1e-12)
        np.testing.assert_allclose(a["T_world_staged"], b["T_world_staged"], atol=1e-12)
    for a, b in zip(again["disassembly"]["paths"], raw["disassembly"]["paths"], strict=True):
        np.testing.assert_allclose(a["removal_poses"], b["removal_poses"], atol=1e-12)


@pytest.mark.parametrize("version", ["1.0", "2.0"])
def test_a_turned_old_frame_file_written_as_3_2_reads_back_the_same(old_file, version):
    box = load_assembly(ROOT / "examples" / "box", units="mm")
    turned = plan_to_dict(read_plan(old_file), box)
    plan = plan_from_dict(as_written_by(version, turned))
    d = plan_to_dict(plan, box)
    if version == "2.0":
        assert _without_id(d) == _without_id(turned)
    assert d["format_version"] == "3.2" and d["scale"]["units_in_file"] == "mm"
    assert plan_to_dict(plan_from_dict(json.loads(json.dumps(d))), box) == d


def test_a_hand_written_old_file_names_its_tool_events_grip_and_ungrip(tmp_path):
    """A 2.3 file of the box's sequence whose events were typed by hand: one arm
    gripping a part and letting go, in the old words."""
    box = sequence_path(ROOT / "examples" / "box", units="mm")
    hand = {k: v for k, v in plan_to_dict(box.plan, box.assembly).items() if k != "scale"}
    first = box.plan.disassembly.assembly_order[0]
    hand["format_version"] = "2.3"
    hand["workcell"] = {"arm_model": "ur5", "T_world_base": {"A": np.eye(4).tolist()}}
    hand["events"] = json.loads(
        f'[{{"time_s": 1.0, "arm": "A", "kind": "suction_on", "part": "{first}"}},'
        f' {{"time_s": 2.5, "arm": "A", "kind": "suction_off", "part": "{first}"}}]'
    )
    hand["plan_id"] = plan_id_of(hand)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(hand))
    plan = read_plan(path)
    assert [(e.time_s, e.kind, e.part) for e in plan.events] == [
        (1.0, "grip", first),
        (2.5, "ungrip", first),
    ]
    assert plan.blueprint_units == "mm"  # from the file's blueprint record
    assert [e["kind"] for e in plan_to_dict(plan)["events"]] == ["grip", "ungrip"]
