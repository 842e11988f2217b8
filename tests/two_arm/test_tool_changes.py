"""Tool changes within a plan, in the shipped UR5e cell with a changer per arm: a
stack of two blocks no jaws can grip and a 12 mm square rod no cup can hold. Arm A
places the base, B the block while A holds, then A changes its cup for the 2F-85 at
its stand (B holding the block meanwhile) and places the rod. The plan passes the
independent checker and the MuJoCo validator, reads back, exports its change to
URScript and shows it on the page; a change moved off the dock is caught."""

from __future__ import annotations

import copy
import csv
import json
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from checkers.urscript import lint
from conftest import TINY, write_stl_folder

from furniplan.cell import load_cell
from furniplan.check import check_plan_file, check_two_arm_plan
from furniplan.io import (
    export_plan,
    plan_from_dict,
    plan_id_of,
    plan_to_dict,
    read_plan,
    validate_plan_json,
    write_plan,
)
from furniplan.output.replay_data import replay_data
from furniplan.pipeline import Site, plan_path
from furniplan.sim import validate_plan
from furniplan.two_arm import ChangeOffer, schedule

ROOT = Path(__file__).resolve().parents[2]
CELL = ROOT / "examples" / "cells" / "ur5e-changers.yaml"
# Millimetres: every block wider than a 2F-85 opens (85 mm), the rod narrower than a cup.
STACK = {
    "base": ((240, 160, 100), (0, 0, 50)),
    "block": ((200, 100, 100), (0, 0, 150)),
    "rod": ((12, 120, 12), (70, 0, 206)),
}


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    folder = write_stl_folder(tmp_path_factory.mktemp("stack") / "stack", STACK)
    outcome = plan_path(folder, units="mm", site=Site(load_cell(CELL)))
    path = write_plan(outcome.plan, folder.parent / "plan.json", outcome.assembly)
    return outcome.plan, outcome.assembly, path


def test_arm_a_changes_its_cup_for_the_jaws_to_place_the_rod(planned):
    plan, _, _ = planned
    assert [(s.part, s.arm, s.hold_arm) for s in plan.steps] == [
        ("base", "A", None), ("block", "B", "A"), ("rod", "A", "B"),
    ]  # fmt: skip
    (change,) = plan.tool_changes
    assert (change.arm, change.from_tool, change.tool, change.part) == (
        "A", "suction:30", "2f85", "rod",
    )  # fmt: skip
    assert change.duration_s == 8.0  # the changer's change_s, counted in the cycle
    assert [dict(s.tools) for s in plan.steps] == [
        {"A": "suction:30", "B": "suction:30"},
        {"A": "suction:30", "B": "suction:30"},
        {"A": "2f85", "B": "suction:30"},
    ]
    assert list(plan.arm_tools["A"]) == ["suction:30", "2f85"]
    assert plan.tool_spec_at("A", change.time_s) == "suction:30"
    assert plan.tool_spec_at("A", change.time_s + change.duration_s) == "2f85"
    # In the rod's step, A goes to its stand, down, changes, up, then to the rod.
    rod = plan.steps[2]
    kinds = [s.kind for s in rod.segments if s.arm == "A"]
    assert kinds[:6] == ["transit", "dock", "change", "dock", "transit", "approach"]
    still = next(s for s in rod.segments if s.kind == "change")
    assert still.start_s == change.time_s and still.end_s == change.time_s + 8.0
    np.testing.assert_array_equal(still.q[0], still.q[-1])
    # B holds the block all through A's change.
    held = [s for s in rod.segments if s.arm == "B" and s.kind == "hold"]
    assert held[0].start_s <= still.start_s and still.end_s <= held[0].end_s
    assert plan.tool_choice is not None and "A takes 2f85 at step 3" in plan.tool_choice.chosen


def test_the_plan_passes_the_checker_and_the_simulator(planned):
    plan, assembly, path = planned
    checked = check_two_arm_plan(plan, assembly)
    assert checked.ok, checked.problems
    assert check_plan_file(path).ok
    report = validate_plan(plan, assembly)
    assert report.ok, report.summary()


def test_the_change_reads_back_as_plan_json_3_2(planned):
    plan, assembly, path = planned
    raw = json.loads(path.read_text())
    validate_plan_json(raw)
    assert raw["format_version"] == "3.2"
    assert list(raw["workcell"]["arm_tools"]["A"]) == ["suction:30", "2f85"]
    (event,) = [e for e in raw["events"] if e["kind"] == "tool_change"]
    assert {k: event[k] for k in ("from_tool", "tool", "duration_s")} == {
        "from_tool": "suction:30", "tool": "2f85", "duration_s": 8.0,
    }  # fmt: skip
    back = read_plan(path)
    assert plan_to_dict(back, assembly) == plan_to_dict(plan, assembly)
    assert (
        plan_to_dict(plan_from_dict(json.loads(json.dumps(raw))), assembly)["plan_id"]
        == (raw["plan_id"])
    )


def _corrupted(raw: dict, tmp_path: Path, change) -> Path:  # noqa: ANN001
    bad = copy.deepcopy(raw)
    change(bad)
    bad["plan_id"] = plan_id_of(bad)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    return path


def test_a_change_away_from_the_dock_is_caught(planned, tmp_path):
    plan, assembly, path = planned
    raw = json.loads(path.read_text())

    def earlier(d: dict) -> None:  # the change while the arm still moves to its stand
        next(e for e in d["events"] if e["kind"] == "tool_change")["time_s"] -= 2.0

    def stand_moved(d: dict) -> None:  # the dock 5 cm off where the arm changes
        d["workcell"]["cell"]["arms"]["A"]["tool_changer"]["stand_m"][0] += 0.05

    moving = check_plan_file(_corrupted(raw, tmp_path, earlier))
    assert any("moves while it changes its tool" in p for p in moving.problems)
    off = _corrupted(raw, tmp_path, stand_moved)
    assert any("50.0 mm from the dock" in p for p in check_plan_file(off).problems)
    report = validate_plan(read_plan(off), assembly)
    assert not report.ok and any("from the dock" in e for e in report.errors)


def test_a_change_to_a_tool_off_the_stand_is_caught(planned, tmp_path):
    _, _, path = planned
    raw = json.loads(path.read_text())

    def other_tool(d: dict) -> None:
        d["workcell"]["cell"]["arms"]["A"]["tool_changer"]["tools"] = ["suction:30"]

    found = check_plan_file(_corrupted(raw, tmp_path, other_tool)).problems
    assert any("takes 2f85, not a tool of its stand" in p for p in found)


def test_urscript_changes_the_tool_with_the_lock_output_and_the_jaws_io(planned, tmp_path):
    plan, _, path = planned
    export_plan(path, "urscript", tmp_path / "out")
    text = (tmp_path / "out" / "arm_A.script").read_text()
    assert lint(text) == []
    assert "global LOCK_OUT = 2" in text
    leave = text[text.index("def tool_leave_1():") : text.index("def tool_take_1():")]
    assert "set_tool_digital_out(VACUUM_OUT, False)" in leave
    assert "set_standard_digital_out(LOCK_OUT, False)" in leave
    take = text[text.index("def tool_take_1():") :]
    take = take[: take.index("  end")]
    assert "set_standard_digital_out(LOCK_OUT, True)" in take
    assert "rq_activate_and_wait()" in take and "set_tcp(p[0, 0, 0.1" in take
    main = text[text.index("movej(") :]
    order = [main.index(w) for w in ('cup_on("base")', "tool_leave_1()", "tool_take_1()",
                                      'jaws_close("rod")')]  # fmt: skip
    assert order == sorted(order)
    # The payload: the cup (0.3 kg) until the change, the 2F-85 (0.925 kg) once it is
    # locked on, and the 2F-85 with the rod after the jaws close on it.
    payloads = re.findall(r"^  (\w+)\(.*\)\n  set_payload\(([\d.e-]+),", main, re.M)
    assert payloads == [
        ("cup_on", payloads[0][1]), ("cup_off", "0.3"), ("tool_take_1", "0.925"),
        ("jaws_close", payloads[3][1]), ("jaws_release", "0.925"),
    ]  # fmt: skip
    rod_kg = 0.012 * 0.12 * 0.012 * plan.density_kg_m3
    assert float(payloads[3][1]) == pytest.approx(0.925 + rod_kg)
    assert "  set_payload(0.3, [0.0, 0.0, 0.06])" in text[: text.index("movej(")]
    b = (tmp_path / "out" / "arm_B.script").read_text()
    assert "LOCK_OUT" not in b and lint(b) == []  # B keeps its cup: as before


def test_the_csv_names_the_tool_on_the_arm_at_each_sample(planned, tmp_path):
    plan, _, path = planned
    export_plan(path, "csv", tmp_path / "out")
    (change,) = plan.tool_changes
    for arm in "AB":
        with (tmp_path / "out" / f"arm_{arm}.csv").open() as f:
            rows = list(csv.DictReader(f))
        tools = [r["tool"] for r in rows]
        if arm == "B":  # B keeps its cup
            assert set(tools) == {"suction:30"}
            continue
        # A's cup until the first sample after the change ends, then the 2F-85.
        n = tools.index("2f85")
        assert set(tools[:n]) == {"suction:30"} and set(tools[n:]) == {"2f85"}
        end = change.time_s + change.duration_s
        assert float(rows[n - 1]["time_s"]) <= end < float(rows[n]["time_s"])
        # Each grip and let go under the tool that makes it: the rod by the jaws.
        held = {r["held_part"]: r["tool"] for r in rows if r["held_part"]}
        assert held == {"base": "suction:30", "rod": "2f85"}


def test_the_mjcf_scene_names_each_tools_geoms_for_the_csvs_tool_column(planned, tmp_path):
    _, _, path = planned
    export_plan(path, "mjcf", tmp_path / "out")
    xml = (tmp_path / "out" / "scene.xml").read_text()
    note = re.search(r"Arm A carries 2 tools, (.*?); the first on\.", xml)
    assert note is not None and "Arm B carries" not in xml  # B keeps its cup
    tools = dict(re.findall(r"(\S+) \(TCP site (\w+), geoms [^)]*\)", note[1]))
    assert tools == {"suction:30": "A_tcp", "2f85": "A_tcp1"}
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "scene.xml"))
    geoms = dict(re.findall(r"(\S+) \(TCP site \w+, geoms ([^)]*)\)", note[1]))
    for spec, names in geoms.items():  # the cup on at the start, the jaws off
        on = spec == "suction:30"
        for name in names.split():
            assert model.geom(name).contype == on and model.geom(name).rgba[3] == on


def test_the_page_lists_the_change_and_shows_the_tool_on_the_arm(planned):
    plan, assembly, _ = planned
    data = replay_data(plan, assembly)
    assert data["steps"][2]["changes"] == ["arm A: change tool suction:30 → 2f85 (for rod)"]
    arm_a = next(a for a in data["arms"] if a["name"] == "A")
    assert [t["spec"] for t in arm_a["tools"]] == ["suction:30", "2f85"]
    assert {s.get("tool") for s in arm_a["shapes"]} >= {-1, 0}
    assert {b["tool"] for b in arm_a["boxes"]} == {1}  # the jaws' boxes


def test_each_arm_keeps_a_tool_while_it_picks_up_its_parts_and_takes_the_longest_run():
    picks = {
        ("p1", "cup"): True, ("p2", "cup"): False, ("p3", "cup"): True, ("p4", "cup"): True,
        ("p1", "jaws"): False, ("p2", "jaws"): True, ("p3", "jaws"): True, ("p4", "jaws"): False,
    }  # fmt: skip
    offer = ChangeOffer({"A": ("cup", "jaws"), "B": ("cup",)}, lambda p, s: picks[(p, s)], {})
    order = ("p1", "p2", "p3", "p4")
    out = schedule(offer, order, ("A", "A", "A", "B"), ("A", "B"))
    assert not isinstance(out, Exception)
    # A: cup for p1, jaws for p2 (and it keeps them for p3), B: its cup for p4.
    assert [dict(c)["A"] for c in out.configs] == ["cup", "jaws", "jaws", "jaws"]
    assert out.changes == {1: ("A", "cup", "jaws")}
    assert out.first_tools() == {"A": "cup", "B": "cup"}
    failed = schedule(offer, order, ("A", "B", "A", "B"), ("A", "B"))
    assert isinstance(failed, Exception) and failed.part == "p2" and failed.arm == "B"


def test_ros2_names_the_changers_lock_output_at_the_change(planned, tmp_path):
    plan, _, path = planned
    export_plan(path, "ros2", tmp_path / "ros")
    doc = yaml.safe_load((tmp_path / "ros" / "arm_A.ros2.yaml").read_text())
    kinds = [(e["kind"], (e.get("set_io") or {}).get("pin")) for e in doc["tool_events"]]
    assert kinds == [("grip", 16), ("ungrip", 16), ("tool_release", 2), ("tool_lock", 2),
                     ("grip", None), ("ungrip", None)]  # fmt: skip
    (change,) = plan.tool_changes
    lock = doc["tool_events"][3]
    assert lock["time_s"] == change.time_s + change.duration_s and lock["tool"] == "2f85"


def test_the_checker_collides_the_tool_on_the_arm_before_and_after_the_change(planned, tmp_path):
    """The stand raised 15 cm into the dock's way: the cup hits it on the way down,
    the jaws' shapes on the way up, each tool at its time."""
    _, _, path = planned
    raw = json.loads(path.read_text())
    (change,) = [e for e in raw["events"] if e["kind"] == "tool_change"]

    def raised(d: dict) -> None:
        stand = next(o for o in d["workcell"]["cell"]["obstacles"] if o["name"] == "tool stand A")
        stand["centre_m"][2] += 0.15

    found = check_plan_file(_corrupted(raw, tmp_path, raised)).problems
    hits = [(p.split(" hits ")[0], float(p.rsplit(" at ", 1)[1][:-2])) for p in found
            if "hits part \"obstacle 'tool stand A'\"" in p]  # fmt: skip
    cup = [t for what, t in hits if what in ("arm A cup", "arm A tool")]
    jaws = [t for what, t in hits if what.split()[-1].startswith(("pad", "finger", "palm"))]
    assert cup and max(cup) <= change["time_s"]
    assert jaws and min(jaws) >= change["time_s"] + change["duration_s"]


def test_no_change_where_one_tool_picks_up_every_part(tmp_path):
    """Two boards a cup picks up, in the changer cell: the arms alternate with fixed
    tools, so no plan with changes is tried and plan.json records none."""
    folder = write_stl_folder(tmp_path / "tiny", TINY)
    plan = plan_path(folder, units="mm", site=Site(load_cell(CELL))).plan
    assert plan.tool_changes == () and plan.arm_tools == {}
    assert all(not s.tools for s in plan.steps)
    assert plan.tool_choice is not None and "takes" not in plan.tool_choice.chosen
    raw = plan_to_dict(plan)
    assert "arm_tools" not in raw["workcell"] and all("tools" not in s for s in raw["steps"])
