"""Plan outputs: plan.json (schema, round trip), the replay data, PNG figures, summaries."""

from __future__ import annotations

import copy
import io
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from rich.console import Console

from furniplan.errors import BlueprintError, ConfigError
from furniplan.geometry import Assembly
from furniplan.grasps import Grasp
from furniplan.io import (
    EVENTS_RENAMED,
    OUTPUT_NAMES,
    plan_from_dict,
    plan_id,
    plan_to_dict,
    read_plan,
    validate_plan_json,
    write_outputs,
    write_plan,
)
from furniplan.io.plan_schema import plan_schema
from furniplan.output import (
    arm_views,
    exploded_figure,
    part_poses_at,
    print_summary,
    replay_html,
    step_spans,
    storyboard_figure,
    summary_dict,
    write_exploded_png,
    write_storyboard_png,
)
from furniplan.output.replay_data import replay_data
from furniplan.pipeline import sequence_path
from furniplan.plan import (
    EVENT_KINDS,
    PLAN_FORMAT_VERSION,
    SEGMENT_KINDS,
    Event,
    Plan,
    Segment,
    Step,
)
from furniplan.robot import HOME_Q, ROBOTIQ_2F85, VacuumTool, default_workcell
from furniplan.sequence import DisassemblyPlan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def hand_arm_plan(
    assembly: Assembly, sequence: DisassemblyPlan, samples: int = 8, dt: float = 0.1
) -> Plan:
    """A two-arm plan built by hand from real IK: top-face grasps, parts staged beside
    their arm, Cartesian moves sampled and solved pose by pose (collisions unchecked)."""
    cell = default_workcell()
    kin = {a: cell.kinematics(a) for a in cell.arm_names}
    q_now = {a: HOME_Q.copy() for a in cell.arm_names}
    steps, events, held, t = [], [], {}, 0.0

    def solve(arm: str, poses: list[np.ndarray], q_ref: np.ndarray) -> np.ndarray:
        qs = [q_ref]
        for T in poses:
            q = kin[arm].ik_closest(T, qs[-1])
            assert q is not None, "pose out of reach"
            qs.append(q)
        return np.array(qs[1:])

    def line(T0: np.ndarray, T1: np.ndarray) -> list[np.ndarray]:
        out = []
        for u in np.linspace(0.0, 1.0, samples):
            T = T0.copy()
            T[:3, 3] = (1 - u) * T0[:3, 3] + u * T1[:3, 3]
            out.append(T)
        return out

    for i, name in enumerate(sequence.assembly_order):
        arm, other = cell.arm_names[i % 2], cell.arm_names[(i + 1) % 2]
        path = sequence.finishing_path(name)
        T_part_tcp = np.eye(4)
        T_part_tcp[:3, :3] = np.diag([1.0, -1.0, -1.0])
        T_part_tcp[2, 3] = assembly.part(name).mesh.bounds[1, 2]
        staged = path[0].copy()
        staged[:3, 3] = [0.45 if arm == "A" else -0.45, -0.4, path[-1][2, 3]]
        grip = staged @ T_part_tcp
        pre = grip.copy()
        pre[2, 3] += 0.1
        start, segs = t, []
        moves: list[tuple[str, np.ndarray, str | None]] = []
        q = solve(arm, [pre], q_now[arm])[-1]
        moves.append(("transit", np.linspace(q_now[arm], q, samples), None))
        moves.append(("approach", solve(arm, line(pre, grip), q), None))
        moves.append(("lift", solve(arm, line(grip, pre), moves[-1][1][-1]), name))
        q = moves[-1][1][-1]
        q_start = solve(arm, [path[0] @ T_part_tcp], q)[-1]
        moves.append(("carry", np.linspace(q, q_start, samples), name))
        inserting = [P @ T_part_tcp for k in range(len(path) - 1) for P in line(*path[k : k + 2])]
        moves.append(("insert", solve(arm, inserting, q_start), name))
        for kind, qs, part in moves:
            if kind == "lift":
                events.append(Event(t, arm, "grip", name))
            times = t + dt * np.arange(len(qs))
            segs.append(Segment(arm, kind, times, qs, part))
            t = float(times[-1])
        if other in held:
            events.append(Event(t, other, "release", held[other]))
            events.append(Event(t, other, "ungrip", held.pop(other)))
        events.append(Event(t, arm, "hold", name))
        held[arm] = name
        q_now[arm] = segs[-1].q[-1]
        if i > 0:
            still = np.stack([q_now[other]] * 2)
            segs.append(Segment(other, "hold", np.array([start, t]), still, held.get(other)))
        hold_arm = other if i else None
        grasp = Grasp(T_part_tcp, 0)
        steps.append(Step(i, name, arm, hold_arm, grasp, staged, tuple(segs), start, t))
    bases = {a: cell.mount(a).T_world_base.copy() for a in cell.arm_names}
    events.sort(key=lambda e: e.time_s)
    return Plan(
        "planned", assembly.name, assembly.source, cell.arm.name, bases, sequence,
        tuple(steps), tuple(events), "", {"total_s": 1.0},
    )  # fmt: skip


@pytest.fixture(scope="module")
def table():
    return sequence_path(EXAMPLES / "table", units="mm")


@pytest.fixture(scope="module")
def box():
    return sequence_path(EXAMPLES / "box", units="mm")


@pytest.fixture(scope="module")
def box_arms(box):
    return hand_arm_plan(box.assembly, box.plan.disassembly), box.assembly


@pytest.fixture(scope="module")
def no_plan(box):
    reason = "no suction grasp for part 'left': its flat faces are too small\nleft: blocked by top"
    return Plan("no-plan", "box", "examples/box", "", {}, None, reason=reason), box.assembly


@pytest.fixture(scope="module", params=["table", "box", "box_arms", "no_plan"])
def any_plan(request) -> tuple[Plan, Assembly]:
    value = request.getfixturevalue(request.param)
    return value if isinstance(value, tuple) else (value.plan, value.assembly)


# -- plan.json ---------------------------------------------------------------------


def test_schema_validates_every_plan(any_plan):
    plan, assembly = any_plan
    validate_plan_json(plan_to_dict(plan))
    validate_plan_json(json.loads(json.dumps(plan_to_dict(plan, assembly))))


def test_round_trip_is_exact(any_plan, tmp_path):
    plan, assembly = any_plan
    path = write_plan(plan, tmp_path / "plan.json", assembly)
    back = read_plan(path)
    assert plan_to_dict(back) == plan_to_dict(plan)
    assert back.reason == plan.reason
    for a, b in zip(back.steps, plan.steps, strict=True):
        for sa, sb in zip(a.segments, b.segments, strict=True):
            assert np.array_equal(sa.q, sb.q) and np.array_equal(sa.times, sb.times)
        assert np.array_equal(a.grasp.T_part_tcp, b.grasp.T_part_tcp)
    assert plan_from_dict(plan_to_dict(back)).duration_s == plan.duration_s


def test_part_records(box_arms):
    plan, assembly = box_arms
    d = plan_to_dict(plan, assembly)
    assert [p["name"] for p in d["parts"]] == list(assembly.names)
    step = {s.part: s for s in plan.steps}
    for rec in d["parts"]:
        assert Path(rec["source"]).name == f"{rec['name']}.stl"
        assert np.allclose(rec["T_world_final"], assembly.part(rec["name"]).T_world_part)
        assert rec["T_world_staged"] == step[rec["name"]].T_world_staged.tolist()
        assert rec["arm"] == step[rec["name"]].arm
    assert d["blueprint"]["units_in_file"] == "mm" and d["blueprint"]["up_in_file"] == "z"


def test_no_plan_form(no_plan):
    plan, _ = no_plan
    d = plan_to_dict(plan)
    assert d["status"] == "no-plan"
    assert d["reason"].startswith("no suction grasp") and d["details"] == ["left: blocked by top"]
    bad = dict(d, reason="", details=[])
    with pytest.raises(BlueprintError, match="/reason"):
        validate_plan_json(bad)


def test_schema_errors_name_the_path(box_arms):
    plan, _ = box_arms
    d = plan_to_dict(plan)
    bad = copy.deepcopy(d)
    bad["steps"][1]["segments"][0]["q_rad"][2] = [0.0] * 5
    with pytest.raises(BlueprintError, match=re.escape("/steps/1/segments/0/q_rad/2")):
        validate_plan_json(bad)
    bad = copy.deepcopy(d)
    bad["steps"][0]["segments"][1]["times_s"] = bad["steps"][0]["segments"][1]["times_s"][:-1]
    with pytest.raises(BlueprintError, match=re.escape("/steps/0/segments/1")):
        validate_plan_json(bad)
    bad = copy.deepcopy(d)
    bad["events"][0]["kind"] = "grab"
    with pytest.raises(BlueprintError, match=re.escape("/events/0/kind")):
        validate_plan_json(bad)


def test_read_plan_rejects_invalid_file(box_arms, tmp_path):
    d = plan_to_dict(box_arms[0])
    d["workcell"]["T_world_base"]["A"] = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(d))
    with pytest.raises(BlueprintError, match=re.escape("/workcell/T_world_base/A")):
        read_plan(path)


def test_schema_kinds_match_the_code():
    defs = plan_schema()["$defs"]
    assert tuple(defs["segment"]["properties"]["kind"]["enum"]) == SEGMENT_KINDS
    # 3.0 and later files name the kinds of EVENT_KINDS; older ones their names before 3.0.
    current = next(
        rule["then"]
        for rule in plan_schema()["allOf"]
        if PLAN_FORMAT_VERSION in rule["if"]["properties"].get("format_version", {}).get("enum", ())
        and "events" in rule["then"].get("properties", {})
    )
    kinds = current["properties"]["events"]["items"]["properties"]["kind"]["enum"]
    assert tuple(kinds) == EVENT_KINDS
    every = defs["event"]["properties"]["kind"]["enum"]
    assert set(every) == set(EVENT_KINDS) | set(EVENTS_RENAMED)


# -- replay data and page -------------------------------------------------------------


def test_parts_end_home_and_start_staged(box_arms):
    plan, assembly = box_arms
    kin = {a.name: a.kinematics for a in arm_views(plan)}
    times = np.array([0.0, plan.duration_s])
    poses, shown = part_poses_at(plan, assembly, kin, times)
    for step in plan.steps:
        assert np.allclose(poses[step.part][0], step.T_world_staged)
        assert np.allclose(poses[step.part][1], assembly.part(step.part).T_world_part, atol=1e-6)
        assert shown[step.part].all()


def test_no_arms_parts_fly_along_finishing_paths(table):
    plan, assembly = table.plan, table.assembly
    spans = step_spans(plan)
    assert [s.part for s in spans] == list(plan.disassembly.assembly_order)
    t = np.array([s.start_s for s in spans] + [spans[-1].end_s])
    poses, shown = part_poses_at(plan, assembly, {}, t)
    for k, s in enumerate(spans):
        assert np.allclose(poses[s.part][k], plan.disassembly.finishing_path(s.part)[0])
        assert not shown[s.part][:k].any() and shown[s.part][k:].all()
        assert np.allclose(poses[s.part][-1], assembly.part(s.part).T_world_part)


def test_arm_primitives_follow_forward_kinematics(box_arms):
    plan, _ = box_arms
    arm = arm_views(plan)[0]
    q = np.stack([HOME_Q, plan.steps[0].segments[-1].q[-1]])
    ends = arm.segments_at(q)
    assert ends.shape == (2, len(arm.shapes), 2, 3)
    # The cup's far end is the TCP.
    cup = [s.name for s in arm.shapes].index("tool_cup")
    assert np.allclose(ends[:, cup, 1], arm.kinematics.tcp(q)[:, :3, 3], atol=1e-9)
    # The base stands on the pedestal's top.
    assert np.allclose(ends[:, 0, 0], plan.T_world_base["A"][:3, 3], atol=1e-9)


def test_replay_page_is_self_contained(box_arms, table):
    for plan, assembly in (box_arms, (table.plan, table.assembly)):
        page = replay_html(plan, assembly, plan_id=plan_id(plan, assembly))
        assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
        assert "<script src" not in page and "<link" not in page
        data = json.loads(
            re.search(r'id="furniplan-data">(.*?)</script>', page, re.S).group(1)  # type: ignore[union-attr]
        )
        assert [s["part"] for s in data["steps"]] == list(plan.disassembly.assembly_order)
        assert len(data["arms"]) == (2 if plan.steps else 0)
    assert (
        len(
            replay_html(
                table.plan, table.assembly, plan_id=plan_id(table.plan, table.assembly)
            ).encode()
        )
        < 20e6
    )


def test_replay_data_sizes(box_arms):
    plan, assembly = box_arms
    d = replay_data(plan, assembly, fps=10)
    n = d["times"]["n"]
    assert n == int(np.ceil(plan.duration_s * 10)) + 1
    import base64

    for arm in d["arms"]:
        ends = np.frombuffer(base64.b64decode(arm["ends"]), dtype="<f4")
        assert ends.size == n * len(arm["shapes"]) * 6
    assert {t["step"] for t in d["tcp"]} == {s.index for s in plan.steps}


def test_the_page_says_what_each_tool_does(box_arms):
    """The events' words come from the arm's tool: a cup's suction, jaws closing."""
    plan, assembly = box_arms
    words = {
        (e["kind"], e["text"].split(" " + e["part"])[0])
        for e in replay_data(plan, assembly, fps=2)["events"]
    }
    assert words == {
        ("grip", "suction on"),
        ("ungrip", "suction off"),
        ("hold", "hold"),
        ("release", "release"),
    }
    jaws = replace(plan, tools={"A": ROBOTIQ_2F85.to_dict(), "B": VacuumTool().to_dict()})
    grip_a = next(e for e in plan.events if e.kind == "grip" and e.arm == "A")
    grip_b = next(e for e in plan.events if e.kind == "grip" and e.arm == "B")
    off_a = next(e for e in plan.events if e.kind == "ungrip" and e.arm == "A")
    assert jaws.event_words(grip_a) == f"close jaws on {grip_a.part}"
    assert jaws.event_words(off_a) == f"open jaws from {off_a.part}"
    assert jaws.event_words(grip_b) == f"suction on {grip_b.part}"


# -- figures ---------------------------------------------------------------------------


def _image(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("L"), dtype=float)


@pytest.mark.parametrize("name", ["table", "box_arms"])
def test_pngs_are_not_blank(name, request, tmp_path):
    value = request.getfixturevalue(name)
    plan, assembly = value if isinstance(value, tuple) else (value.plan, value.assembly)
    for write in (write_exploded_png, write_storyboard_png):
        img = _image(write(plan, assembly, tmp_path / f"{write.__name__}.png"))
        assert img.std() > 10.0
        assert (img < 200).mean() > 0.01  # some drawn, not just text


def test_storyboard_has_one_panel_per_step(table, box_arms):
    for plan, assembly in ((table.plan, table.assembly), box_arms):
        fig = storyboard_figure(plan, assembly)
        n = len(step_spans(plan))
        assert len(fig.axes) == n
        assert [ax.get_title().split(". ", 1)[1].split(" ·")[0] for ax in fig.axes] == list(
            plan.disassembly.assembly_order
        )
        # Every panel's region of the image holds a drawing.
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=60)
        img = np.asarray(Image.open(buf).convert("L"), dtype=float)
        h, w = img.shape
        for ax in fig.axes:
            x0, y0, x1, y1 = ax.get_position().extents
            panel = img[int((1 - y1) * h) : int((1 - y0) * h), int(x0 * w) : int(x1 * w)]
            assert panel.std() > 5.0


def test_exploded_numbers_parts_in_order(table):
    fig = exploded_figure(table.plan, table.assembly)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == [str(i + 1) for i in range(len(table.assembly.parts))]


def test_no_plan_figures(no_plan, tmp_path):
    plan, assembly = no_plan
    assert len(storyboard_figure(plan, assembly).axes) == 1
    assert _image(write_storyboard_png(plan, assembly, tmp_path / "s.png")).std() > 5.0
    assert "No Plan Possible" in replay_html(plan, assembly, plan_id=plan_id(plan, assembly))


# -- terminal and all outputs ---------------------------------------------------------


def test_summary(box_arms, table):
    plan, _ = box_arms
    s = summary_dict(plan)
    json.dumps(s)
    assert [r["part"] for r in s["steps"]] == [st.part for st in plan.steps]
    assert [r["arm"] for r in s["steps"]] == [st.arm for st in plan.steps]
    assert all(r["path_length_m"] > 0 for r in s["steps"])
    assert s["duration_s"] == pytest.approx(plan.duration_s)
    console = Console(record=True, width=120)
    print_summary(console, plan)
    text = console.export_text()
    for st in plan.steps:
        assert st.part in text
    assert summary_dict(table.plan)["steps"][0]["arm"] is None


def test_write_outputs(table, tmp_path):
    paths = write_outputs(table.plan, table.assembly, tmp_path / "out").paths
    assert [p.name for p in paths] == list(OUTPUT_NAMES)
    assert all(p.stat().st_size > 0 for p in paths)
    visible = sorted(p.name for p in (tmp_path / "out").iterdir() if not p.name.startswith("."))
    assert visible == sorted(OUTPUT_NAMES)
    read_plan(paths[0])


def test_a_name_taken_by_a_file_furniplan_did_not_write_is_refused(table, tmp_path):
    out = tmp_path / "out"
    (out / "storyboard.png").mkdir(parents=True)
    with pytest.raises(ConfigError, match="storyboard.png, which furniplan did not write"):
        write_outputs(table.plan, table.assembly, out)
    assert [p.name for p in out.iterdir()] == ["storyboard.png"]


# -- each arm's own tool on the page and in the figures ---------------------------------


@pytest.fixture(scope="module")
def box_jaws(box_arms):
    """The hand-made plan with a 2F-85 on arm B, gripping its parts 20 mm wide."""
    from dataclasses import replace

    from furniplan.robot import ROBOTIQ_2F85

    plan, assembly = box_arms
    steps = tuple(
        replace(s, grasp=replace(s.grasp, width_m=0.02)) if s.arm == "B" else s for s in plan.steps
    )
    return replace(plan, steps=steps, tools={"B": ROBOTIQ_2F85.to_dict()}), assembly


def test_page_data_has_each_arms_tool_and_the_jaws_as_the_simulator_opens_them(box_jaws):
    import base64

    from furniplan.plan_timeline import PlanTimeline

    plan, assembly = box_jaws
    data = replay_data(plan, assembly)
    arms = {a["name"]: a for a in data["arms"]}
    assert arms["A"]["tool"]["kind"] == "suction" and arms["A"]["boxes"] == []
    assert "tool_cup" in [s["name"] for s in arms["A"]["shapes"]]
    assert arms["B"]["tool"]["name"] == "2f85"
    assert "tool_cup" not in [s["name"] for s in arms["B"]["shapes"]]
    names = [b["name"] for b in arms["B"]["boxes"]]
    assert names == ["tool_palm", "tool_finger_l", "tool_pad_l", "tool_finger_r", "tool_pad_r"]

    n = data["times"]["n"]
    times = np.linspace(0.0, data["duration"], n)
    width = np.frombuffer(base64.b64decode(arms["B"]["jaw_width"]), "<f4")
    timeline = PlanTimeline(plan)
    assert np.allclose(width, [timeline.jaw_width("B", t) for t in times], atol=1e-6)
    assert np.allclose(np.unique(width.round(4)), [0.02, 0.03])  # closed; open 5 mm a side
    poses = np.frombuffer(base64.b64decode(arms["B"]["box_poses"]), "<f4").reshape(n, 5, 3, 4)
    left, right = (
        poses[:, names.index("tool_pad_l"), :, 3],
        poses[:, names.index("tool_pad_r"), :, 3],
    )
    thickness = plan.tools["B"]["finger_thickness_m"]
    assert np.allclose(np.linalg.norm(left - right, axis=1) - thickness, width, atol=1e-5)
    # The TCP of the 2F-85 (not the cup's) carries the parts: midway between the pads.
    view = {v.name: v for v in arm_views(plan)}["B"]
    assert view.kinematics.T_flange_tcp[2, 3] == pytest.approx(0.145)


def test_storyboard_draws_the_placing_arms_tool(box_arms, box_jaws):
    from furniplan.output import placing_tool_pose, plan_tool, tool_mesh

    plan, assembly = box_jaws
    step = next(s for s in plan.steps if s.arm == "B")
    tool = plan_tool(plan, "B")
    T, width = placing_tool_pose(plan, step, assembly.part(step.part).T_world_part, tool)
    assert width == pytest.approx(0.02)  # closed on the part as it arrives home
    assert len(tool_mesh(tool, width).split(only_watertight=False)) == 5
    cup = tool_mesh(plan_tool(plan, "A"))
    assert cup.bounds[1, 2] == pytest.approx(plan.tool_length_m)
    from matplotlib.collections import PolyCollection

    def faces(fig) -> list[int]:
        return [
            sum(len(c.get_facecolor()) for c in ax.collections if type(c) is PolyCollection)
            for ax in fig.axes
        ]

    plain, jaws = faces(storyboard_figure(*box_arms)), faces(storyboard_figure(plan, assembly))
    extra = len(tool_mesh(tool, width).faces) - len(cup.faces)
    for s, n0, n1 in zip(plan.steps, plain, jaws, strict=True):
        assert n1 - n0 == (extra if s.arm == "B" else 0), "each panel draws its arm's tool"


def test_jaws_close_to_the_width_a_regrasp_records(box_jaws):
    # A regrasp grips a placed part with another grasp than the one that placed it: the
    # hold event carries that grasp's width, and the simulator's (and the page's) jaws
    # close to it, not to the placing step's.
    from dataclasses import replace

    from furniplan.plan_timeline import PlanTimeline

    plan, _ = box_jaws
    k, hold = next((i, e) for i, e in enumerate(plan.events) if e.kind == "hold" and e.arm == "B")
    events = list(plan.events)
    events[k] = replace(hold, width_m=0.035)
    regrasped = replace(plan, events=tuple(events))
    during = next(h for h in PlanTimeline(regrasped).holds if h.arm == "B" and h.part == hold.part)
    t = 0.5 * (during.start_s + during.end_s)
    assert PlanTimeline(plan).jaw_width("B", t) == pytest.approx(0.02)
    assert PlanTimeline(regrasped).jaw_width("B", t) == pytest.approx(0.035)
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(regrasped))))
    assert back.events[k].width_m == pytest.approx(0.035)


def test_jaws_open_round_the_next_part_from_its_transit_as_the_planner_models_them(box_jaws):
    # Two parts of different widths on arm B: letting go of the first, the jaws stay
    # open round it while they retract; from the transit to the next part on, they
    # open round that one (as the planner checks them), never narrower than it.
    from dataclasses import replace

    from furniplan.plan_timeline import PlanTimeline

    plan, _ = box_jaws
    widths = iter([0.02, 0.04, 0.03, 0.05, 0.025, 0.045])
    steps = tuple(
        replace(s, grasp=replace(s.grasp, width_m=next(widths))) if s.arm == "B" else s
        for s in plan.steps
    )
    plan = replace(plan, steps=steps)
    tl = PlanTimeline(plan)
    holds = [h for h in tl.holds if h.arm == "B"]
    assert len({round(tl.hold_width(h), 4) for h in holds}) >= 2
    segs = tl.segments["B"]
    checked = 0
    for k, seg in enumerate(segs):
        mid = 0.5 * (seg.start_s + seg.end_s)
        if seg.kind == "approach":
            nxt = next(h for h in holds if h.start_s >= seg.end_s - 1e-9)
            assert tl.jaw_width("B", mid) == pytest.approx(tl.hold_width(nxt) + 0.01)
            if k and segs[k - 1].kind == "transit":
                t = 0.5 * (segs[k - 1].start_s + segs[k - 1].end_s)
                assert tl.jaw_width("B", t) == pytest.approx(tl.hold_width(nxt) + 0.01)
            checked += 1
        if seg.kind == "retract":
            prev = [h for h in holds if h.end_s <= seg.start_s + 1e-9][-1]
            assert tl.jaw_width("B", mid) == pytest.approx(tl.hold_width(prev) + 0.01)
            checked += 1
    assert checked >= 2


@pytest.mark.parametrize("count", [3, 10, 11, 25])
def test_part_colours_are_matplotlibs_tab_maps(count):
    """The page's colours, written out without matplotlib, are its tab10 and tab20."""
    from matplotlib import colormaps

    from furniplan.output import part_colours

    names = [f"p{i}" for i in range(count)]
    cmap = colormaps["tab10" if count <= 10 else "tab20"]
    expected = {n: tuple(float(c) for c in cmap(i % cmap.N)[:3]) for i, n in enumerate(names)}
    assert part_colours(names) == expected
