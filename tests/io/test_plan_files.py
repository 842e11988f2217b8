"""plan.json may come from anywhere: crafted files are refused by the reader, naming the
JSON path, so ``view`` and ``validate`` exit 1 and write nothing."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from old_plans import as_written_by
from test_output import hand_arm_plan

from furniplan.cli import ExitCode, main
from furniplan.errors import BlueprintError
from furniplan.io import MAX_LIST, plan_id_of, plan_to_dict, read_plan
from furniplan.pipeline import sequence_path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def good() -> dict:
    box = sequence_path(EXAMPLES / "box", units="mm")
    return plan_to_dict(hand_arm_plan(box.assembly, box.plan.disassembly), box.assembly)


def _seg(d: dict) -> dict:
    return d["steps"][1]["segments"][0]


def _nan_joint(d):
    _seg(d)["q_rad"][0][2] = float("nan")


def _inf_pose(d):
    d["steps"][0]["T_world_staged"][0][3] = float("inf")


def _short_row(d):
    _seg(d)["q_rad"][1] = [0.0] * 5


def _backwards(d):
    t = _seg(d)["times_s"]
    t[1], t[2] = t[2], t[1]


def _million_rows(d):
    _seg(d)["times_s"] = list(range(1_000_000))
    _seg(d)["q_rad"] = [[0, 0, 0, 0, 0, 0]] * 1_000_000


def _unknown_arm(d):
    _seg(d)["arm"] = "C"


def _unknown_event_arm(d):
    d["events"][0]["arm"] = "Z"


def _arm_name_injection(d):
    base = d["workcell"]["T_world_base"]
    base['A" pos="9'] = base.pop("A")


def _not_rigid(d):
    d["disassembly"]["paths"][0]["removal_poses"][1][0][0] = 3.0


def _unknown_part(d):
    d["events"][0]["part"] = "sofa"


def _unknown_event_kind(d):
    d["events"][0]["kind"] = "wiggle"


def _old_event_kind(d):
    d["events"][0]["kind"] = "suction_on"  # the name before 3.0


def _new_event_kind_in_old_file(d):
    old = as_written_by("2.3", d)
    d.clear()
    d.update(old)
    d["events"][0]["kind"] = "grip"


def _no_scale(d):
    del d["scale"]


def _wrong_scale(d):
    d["scale"] = {"units_in_file": "mm", "m_per_unit": 0.01, "factor": 1.0}


CRAFTED = {
    "nan joint": (_nan_joint, "/steps/1/segments/0/q_rad/0/2", "not a finite number"),
    "inf pose": (_inf_pose, "/steps/0/T_world_staged/0/3", "not a finite number"),
    "short row": (_short_row, "/steps/1/segments/0/q_rad/1", ""),
    "backwards": (_backwards, "/steps/1/segments/0/times_s", "times must increase"),
    "million rows": (_million_rows, "/steps/1/segments/0/", f"more than the {MAX_LIST}"),
    "unknown arm": (_unknown_arm, "/steps/1/segments/0/arm", "unknown arm 'C'"),
    "unknown event arm": (_unknown_event_arm, "/events/0/arm", "unknown arm 'Z'"),
    "arm injection": (_arm_name_injection, "/workcell/T_world_base/", "an arm name is"),
    "not rigid": (_not_rigid, "/disassembly/paths/0/removal_poses/1", "must be a rotation"),
    "unknown part": (_unknown_part, "/events/0/part", "unknown part 'sofa'"),
    "unknown event kind": (_unknown_event_kind, "/events/0/kind", "'wiggle' is not one of"),
    "old event kind": (_old_event_kind, "/events/0/kind", "'suction_on' is not one of ['grip'"),
    "new kind, old file": (_new_event_kind_in_old_file, "/events/0/kind", "'grip' is not one of"),
    "no scale": (_no_scale, "format at /:", "'scale' is a required property"),
    "wrong scale": (_wrong_scale, "/scale/m_per_unit", "a unit of 'mm' is 0.001 m"),
}


@pytest.mark.parametrize("case", sorted(CRAFTED))
def test_crafted_plans_are_refused_naming_the_json_path(good, tmp_path, case):
    craft, where, says = CRAFTED[case]
    data = copy.deepcopy(good)
    craft(data)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))  # NaN and Infinity as Python writes them
    with pytest.raises(BlueprintError) as e:
        read_plan(path)
    assert str(path) in str(e.value) and where in str(e.value) and says in str(e.value)


def test_a_nesting_bomb_is_refused(tmp_path):
    for depth in (50, 200_000):
        path = tmp_path / f"bomb{depth}.json"
        path.write_text('{"format": "furniplan-plan", "format_version": "2.0", "x": ' +
                        "[" * depth + "]" * depth + "}")  # fmt: skip
        with pytest.raises(BlueprintError, match="nested"):
            read_plan(path)


def test_not_a_regular_file_is_never_read(tmp_path):
    with pytest.raises(BlueprintError, match="not a regular file"):
        read_plan(tmp_path)
    with pytest.raises(BlueprintError, match="no such plan file"):
        read_plan(tmp_path / "none.json")


def test_version_1_files_still_read(good, tmp_path):
    old = as_written_by("1.0", good)
    (tmp_path / "plan.json").write_text(json.dumps(old))
    assert read_plan(tmp_path / "plan.json").steps
    two = dict(old, format_version="2.0")
    (tmp_path / "plan.json").write_text(json.dumps(two))
    with pytest.raises(BlueprintError, match="plan_id"):
        read_plan(tmp_path / "plan.json")


def test_plan_id_ignores_measured_times_only(good):
    a = copy.deepcopy(good)
    a["stats"]["planning_time_s"] = 123.0
    a["disassembly"]["stats"]["time_s"] = {"search": 9.0}
    assert plan_id_of(a) == good["plan_id"]
    a["steps"][0]["end_s"] += 1.0
    assert plan_id_of(a) != good["plan_id"]


def _run(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as e:
        return int(e.code or 0)


@pytest.mark.parametrize("command", ["view", "validate"])
def test_commands_refuse_crafted_files_and_write_nothing(good, tmp_path, capsys, command):
    data = copy.deepcopy(good)
    _unknown_arm(data)
    plan = tmp_path / "in" / "plan.json"
    plan.parent.mkdir()
    plan.write_text(json.dumps(data))
    out = tmp_path / "out"
    argv = [command, str(plan)] + (["--out", str(out)] if command == "view" else [])
    assert _run(argv) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "/steps/1/segments/0/arm" in err and "Traceback" not in err
    assert not out.exists() and sorted(p.name for p in plan.parent.iterdir()) == ["plan.json"]


@pytest.mark.parametrize(
    "source, says", [("missing.stl", "no such file"), ("notes.txt", "not a mesh file")]
)
def test_part_sources_must_be_mesh_files(good, tmp_path, capsys, source, says):
    (tmp_path / "notes.txt").write_text("not a mesh")
    data = copy.deepcopy(good)
    part = data["parts"][2]  # the path beside the plan and the absolute one
    part["source"] = part["source_abs"] = str(tmp_path / source)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(data))
    assert _run(["view", str(plan), "--out", str(tmp_path / "out")]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "/parts/2/source" in err and says in err
    assert not (tmp_path / "out").exists()


def _row_of_text(d):
    _seg(d)["q_rad"][2][4] = "0.1"


def _bool_joint(d):
    _seg(d)["q_rad"][0][0] = True


def _long_row(d):
    _seg(d)["q_rad"][3] = [0.0] * 7


def _row_not_a_list(d):
    _seg(d)["q_rad"][1] = {"q": 0.0}


def _bool_time(d):
    _seg(d)["times_s"][0] = False


def _time_of_null(d):
    _seg(d)["times_s"][-1] = None


def _intact(d):
    _seg(d)["q_rad"][0][0] = 0  # an int is a JSON number too


@pytest.mark.parametrize(
    "craft",
    [_row_of_text, _bool_joint, _long_row, _short_row, _row_not_a_list, _bool_time,
     _time_of_null, _intact],
)  # fmt: skip
def test_the_quick_test_of_long_arrays_finds_what_the_schema_finds(good, craft):
    """The long arrays of numbers are tested whole first (``plan_schema._items``): the
    error reported is the schema's own, and a valid file passes as it did."""
    import jsonschema

    from furniplan.io import validate_plan_json
    from furniplan.io.plan_schema import plan_schema

    data = copy.deepcopy(good)
    craft(data)
    plain = jsonschema.validators.validator_for(plan_schema())(plan_schema())
    expected = jsonschema.exceptions.best_match(plain.iter_errors(data))
    if expected is None:
        validate_plan_json(data)
        return
    with pytest.raises(BlueprintError) as e:
        validate_plan_json(data)
    where = "/" + "/".join(str(p) for p in expected.absolute_path)
    assert f"at {where}: {expected.message}" in str(e.value)


def test_the_shipped_plan_schema_follows_its_metaschema():
    """Reading a plan trusts the schema it ships (``plan_schema._validator``)."""
    import jsonschema

    from furniplan.io.plan_schema import plan_schema

    jsonschema.validators.validator_for(plan_schema()).check_schema(plan_schema())
