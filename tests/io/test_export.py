"""``furniplan export``: the box planned once, exported in every format and read back
with readers of the test's own (tests/checkers/urscript.py for the programs)."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from checkers.urscript import events, lint, parse, servoj_targets, simulate_io
from test_cli import run_cli

from furniplan.io import export_plan
from furniplan.output import EXPORTS, manifest
from furniplan.robot import ROBOTIQ_2F85

REPO = Path(__file__).resolve().parents[2]
RATE = 125.0
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
          "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")  # fmt: skip


@pytest.fixture(scope="session")
def box_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shipped box, planned with both arms once for every export test."""
    out = tmp_path_factory.mktemp("box")
    r = run_cli("plan", "examples/box", "--units", "mm", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    return out / "plan.json"


@pytest.fixture(scope="session")
def plan_data(box_plan: Path) -> dict:
    return json.loads(box_plan.read_text())


@pytest.fixture(scope="session")
def exported(box_plan: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """format → folder it was exported to, through the command line."""
    out = {}
    for fmt in ("csv", "urscript", "ros2", "mjcf"):
        folder = tmp_path_factory.mktemp(fmt)
        r = run_cli("export", str(box_plan), "--format", fmt, "--out", str(folder))
        assert r.returncode == 0, r.stderr
        out[fmt] = folder
    return out


def read_csv(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """(times (n,), q (n, 6), tool_on (n,), held part per row)."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["time_s", *JOINTS, "tool_on", "held_part", "tool"]
    assert {r["tool"] for r in rows} == {"suction:30"}  # the box's cup, all along
    t = np.array([float(r["time_s"]) for r in rows])
    q = np.array([[float(r[j]) for j in JOINTS] for r in rows])
    return t, q, np.array([r["tool_on"] == "1" for r in rows]), [r["held_part"] for r in rows]


def plan_q(data: dict, arm: str, t: float) -> np.ndarray:
    """The plan's joints at ``t``: linear within a segment, standing still between."""
    segs = sorted(
        (s for st in data["steps"] for s in st["segments"] if s["arm"] == arm),
        key=lambda s: s["times_s"][0],
    )
    last = np.array(segs[0]["q_rad"][0])
    for s in segs:
        times, q = np.array(s["times_s"]), np.array(s["q_rad"])
        if times[0] <= t <= times[-1]:
            return np.array([np.interp(t, times, q[:, j]) for j in range(6)])
        if times[-1] < t:
            last = q[-1]
    return last


def tool_events(data: dict, arm: str) -> list[tuple[float, str, str]]:
    return [
        (e["time_s"], e["kind"], e["part"])
        for e in data["events"]
        if e["arm"] == arm and e["kind"] in ("grip", "ungrip")
    ]


@pytest.mark.parametrize("arm", ["A", "B"])
def test_csv_reads_back_as_the_plan(exported: dict[str, Path], plan_data: dict, arm: str) -> None:
    t, q, on, held = read_csv(exported["csv"] / f"arm_{arm}.csv")
    assert np.allclose(np.diff(t), 1 / RATE) and t[0] == 0.0
    assert t[-1] >= max(st["end_s"] for st in plan_data["steps"])
    expected = np.array([plan_q(plan_data, arm, float(x)) for x in t])
    assert np.abs(q - expected).max() < 1e-9
    changes = np.nonzero(np.diff(on.astype(int)))[0] + 1
    evs = tool_events(plan_data, arm)
    assert len(changes) == len(evs) > 0
    for n, (time_s, kind, part) in zip(changes, evs, strict=True):
        assert abs(t[n] - time_s) <= 1 / RATE
        assert on[n] == (kind == "grip")
        assert held[n] == (part if on[n] else "")


@pytest.fixture(scope="session")
def programs(exported: dict[str, Path]) -> dict[str, str]:
    return {arm: (exported["urscript"] / f"arm_{arm}.script").read_text() for arm in "AB"}


def test_urscript_lints_clean_and_states_its_header(
    programs: dict[str, str], plan_data: dict
) -> None:
    for arm, text in programs.items():
        assert lint(text) == [], arm
        head = text[: text.index("def ")]
        assert "'box'" in head and f"plan.json format {plan_data['format_version']}" in head
        assert "suction" in head and "TCP offset p[0, 0, 0.12, 0, 0, 0]" in head
        assert "joint limits used" in head
        clearance = float(re.search(r"smallest clearance: ([\d.]+) mm", head)[1])
        assert 0.0 < clearance <= 50.0
        assert len(text.encode()) < 4_000_000
        longest = max(len(m.split(",")) for m in re.findall(r"Q = \[([^\]]*)\]", text))
        assert longest <= 600


@pytest.mark.parametrize("arm", ["A", "B"])
def test_urscript_streams_exactly_the_csv(
    programs: dict[str, str], exported: dict[str, Path], arm: str
) -> None:
    prog = parse(programs[arm])
    assert prog.constants["RATE"] == RATE
    ns, targets = servoj_targets(prog)
    _, q, _, _ = read_csv(exported["csv"] / f"arm_{arm}.csv")
    assert np.array_equal(ns, np.arange(len(q))), "every sample streamed once, in order"
    assert np.abs(targets - q).max() < 1e-9


def test_urscript_has_the_plans_tool_and_handover_events(
    programs: dict[str, str], plan_data: dict
) -> None:
    progs = {arm: parse(text) for arm, text in programs.items()}
    for arm, prog in progs.items():
        tools = [(name, label) for name, label in events(prog) if name.startswith("tool")]
        expected = [
            ("tool_on" if kind == "grip" else "tool_off", part)
            for _, kind, part in tool_events(plan_data, arm)
        ]
        assert tools == expected
        # No arm lets go of the assembly before the other holds it: every release
        # waits on a hand-over first; every hold is signalled at once, but for a
        # part the arm lets go of at once (the other arm holding the assembly).
        calls = [
            (n, a[0] if a else "")
            for n, a in prog.main
            if n != "piece" and not n.startswith("piece_")
        ]
        for i, (name, arg) in enumerate(calls):
            if name == "textmsg" and arg.startswith("release "):
                assert calls[i - 1][0] == "handover_wait", (arm, arg)
            if name == "textmsg" and arg.startswith("hold "):
                nxt = [a for n, a in calls[i + 1 : i + 3] if n == "textmsg"]
                let_go = bool(nxt) and nxt[0].startswith("release " + arg.split()[1] + " ")
                assert let_go or calls[i + 1][0] == "handover_signal", (arm, arg)
        holds = [
            e for e in plan_data["events"] if e["arm"] == arm and e["kind"] in ("hold", "release")
        ]
        assert len(
            [1 for n, a in calls if n == "textmsg" and a.startswith(("hold ", "release "))]
        ) == len(holds)
    # Each wait pairs with the other arm's signal, in the same order.
    for a, b in (("A", "B"), ("B", "A")):
        waits = [label for name, label in events(progs[a]) if name == "handover_wait"]
        signals = [label for name, label in events(progs[b]) if name == "handover_signal"]
        assert waits == signals and waits


def test_urscript_handovers_cannot_deadlock(programs: dict[str, str]) -> None:
    progs = {arm: parse(text) for arm, text in programs.items()}
    wiring = {("A", 0): ("B", 0), ("A", 1): ("B", 1), ("B", 0): ("A", 0), ("B", 1): ("A", 1)}
    done = simulate_io(progs, wiring)
    n = sum(1 for p in progs.values() for name, _ in events(p) if name.startswith("handover"))
    assert len(done) == n
    # The simulation does catch a deadlock: B waiting for its second hand-over first.
    b = progs["B"]
    hand = [i for i, (name, _) in enumerate(b.main) if name.startswith("handover")]
    b.main[hand[1]], b.main[hand[2]] = b.main[hand[2]], b.main[hand[1]]
    with pytest.raises(AssertionError, match="deadlock"):
        simulate_io(progs, wiring)


def test_urscript_for_a_parallel_gripper_uses_the_robotiq_urcap(
    box_plan: Path, plan_data: dict, tmp_path: Path
) -> None:
    data = json.loads(json.dumps(plan_data))
    for arm in data["workcell"]["tools"]:
        data["workcell"]["tools"][arm] = ROBOTIQ_2F85.to_dict()
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    written = export_plan(path, "urscript", tmp_path / "out", blueprint=REPO / "examples" / "box")
    text = written[0].read_text()
    assert lint(text) == []
    assert "rq_close_and_wait()" in text and "rq_open_and_wait()" in text
    assert "rq_activate_and_wait()" in text and "set_tool_digital_out" not in text
    # Fully open only once, at the start; then never wider than the plan was checked
    # with: letting go and coming to a part, round it by the open margin (its grasps
    # here are the cup's, 0 mm wide: 10 mm apart).
    assert text.count("rq_open_and_wait()") == 1
    offs = re.findall(r'^\s*tool_off\("[^"]+", ([\d.]+)\)', text, re.M)
    opens = re.findall(r'^\s*jaws_open\("[^"]+", ([\d.]+)\)', text, re.M)
    assert offs and opens
    assert all(float(mm) == pytest.approx(10.0) for mm in offs + opens)
    # The payload: the 2F-85 alone (0.925 kg) at the start and after each let go.
    lets_go = re.findall(r'^\s*tool_off\("[^"]+", [\d.]+\)\n\s*set_payload\(([\d.]+),', text, re.M)
    assert len(lets_go) == len(offs) and set(lets_go) == {"0.925"}
    assert "set_payload(0.925, [0.0, 0.0, " in text[: text.index("movej(")]


@pytest.mark.parametrize("arm", ["A", "B"])
def test_ros2_yaml_loads_and_matches_the_csv(
    exported: dict[str, Path], plan_data: dict, arm: str
) -> None:
    doc = yaml.safe_load((exported["ros2"] / f"arm_{arm}.ros2.yaml").read_text())
    prefix = arm.lower() + "_"
    t, q, _, _ = read_csv(exported["csv"] / f"arm_{arm}.csv")
    for seg in doc["segments"]:
        traj = seg["trajectory"]
        assert traj["joint_names"] == [prefix + j for j in JOINTS]
        times = seg["start_s"] + np.array(
            [
                p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"]
                for p in traj["points"]
            ]
        )
        pos = np.array([p["positions"] for p in traj["points"]])
        inside = (t >= times[0]) & (t <= times[-1])
        got = np.array([[np.interp(x, times, pos[:, j]) for j in range(6)] for x in t[inside]])
        # times are whole nanoseconds: at most π rad/s × 1 ns apart from the plan's
        assert got.size == 0 or np.abs(got - q[inside]).max() < 1e-8
    assert [(e["time_s"], e["kind"], e["part"]) for e in doc["tool_events"]] == tool_events(
        plan_data, arm
    )
    assert {e["set_io"]["pin"] for e in doc["tool_events"]} == {16}


def _replay_collisions(folder: Path) -> list[str]:
    """Replay the exported CSVs in the exported scene, parts following the cup while
    it holds them; contacts deeper than 1 mm other than a cup on its part, and other
    than what the finished assembly has itself."""
    model = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    data = mujoco.MjData(model)
    names = dict(re.findall(r"(part\d+) = (\w+)", (folder / "scene.xml").read_text()))
    body = {
        part: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b, part in names.items()
    }
    qadr = {
        arm: [
            model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{arm}_j{i}")]
            for i in range(6)
        ]
        for arm in "AB"
    }
    tcp = {arm: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{arm}_tcp") for arm in "AB"}
    link6 = {
        arm: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{arm}_link6") for arm in "AB"
    }
    rows = {arm: read_csv(folder / f"arm_{arm}.csv") for arm in "AB"}

    def pose(pos, mat) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = np.asarray(mat).reshape(3, 3), pos
        return T

    def set_part(part: str, T: np.ndarray) -> None:
        adr = model.jnt_qposadr[model.body_jntadr[body[part]]]
        data.qpos[adr : adr + 3] = T[:3, 3]
        mujoco.mju_mat2Quat(data.qpos[adr + 3 : adr + 7], T[:3, :3].ravel())

    grip: dict[str, tuple[str, np.ndarray]] = {}  # arm → (part, T_tcp_part)
    found: dict[tuple[int, int], float] = {}
    n_rows = len(rows["A"][0])
    for n in range(n_rows):
        for sub in (0.0, 1 / 3, 2 / 3) if n + 1 < n_rows else (0.0,):
            for arm in "AB":
                q = rows[arm][1]
                data.qpos[qadr[arm]] = q[n] + sub * (q[min(n + 1, n_rows - 1)] - q[n])
            mujoco.mj_kinematics(model, data)
            for arm in "AB":
                on, held = rows[arm][2][n], rows[arm][3][n]
                T_tcp = pose(data.site_xpos[tcp[arm]], data.site_xmat[tcp[arm]])
                if on and arm not in grip:
                    b = body[held]
                    grip[arm] = (held, np.linalg.inv(T_tcp) @ pose(data.xpos[b], data.xmat[b]))
                if not on:
                    grip.pop(arm, None)
                if arm in grip:
                    set_part(grip[arm][0], T_tcp @ grip[arm][1])
            mujoco.mj_kinematics(model, data)
            mujoco.mj_collision(model, data)
            for k in range(data.ncon):
                c = data.contact[k]
                b1, b2 = model.geom_bodyid[c.geom[0]], model.geom_bodyid[c.geom[1]]
                if any({b1, b2} == {link6[a], body[p]} for a, (p, _) in grip.items()):
                    continue
                key = (min(b1, b2), max(b1, b2))
                found[key] = max(found.get(key, 0.0), -c.dist)
    # what the finished assembly has itself: its contacts at the end, arms clear
    allowed = {}
    for k in range(data.ncon):
        c = data.contact[k]
        b1, b2 = model.geom_bodyid[c.geom[0]], model.geom_bodyid[c.geom[1]]
        allowed[(min(b1, b2), max(b1, b2))] = -c.dist
    return [
        f"{model.body(a).name}-{model.body(b).name}: {depth * 1e3:.1f} mm"
        for (a, b), depth in found.items()
        if depth > 1e-3 + allowed.get((a, b), 0.0)
    ]


def test_mjcf_loads_and_the_csv_replays_without_collision(exported: dict[str, Path]) -> None:
    folder = exported["mjcf"]
    model = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    assert model.nmesh >= 6 and all((folder / "meshes").glob("*.stl"))
    assert _replay_collisions(folder) == []


def _no_plan(data: dict) -> dict:
    d = json.loads(json.dumps(data))
    d.update(status="no-plan", reason="no suction grasp for part 'top'", steps=[], events=[])
    return d


@pytest.mark.parametrize("case", ["no-plan", "newer", "moved-meshes", "unwritable", "bad-io"])
def test_bad_input_is_a_clear_error_and_leaves_no_file(
    case: str, box_plan: Path, plan_data: dict, tmp_path: Path
) -> None:
    path, out, extra, fmt = tmp_path / "plan.json", tmp_path / "out", [], "mjcf"
    data = json.loads(json.dumps(plan_data))
    expect = {
        "no-plan": "no arm program",
        "newer": "newer furniplan",
        "moved-meshes": "--blueprint",
        "unwritable": "cannot be made",
        "bad-io": "signal_pin",
    }[case]
    if case == "no-plan":
        data = _no_plan(data)
    elif case == "newer":
        data["format_version"] = "9.0"
    elif case == "moved-meshes":  # both the path beside the plan and the absolute one
        data["source"] = data["source_abs"] = str(tmp_path / "gone")
    elif case == "unwritable":
        (tmp_path / "file").write_text("a file, not a folder")
        out, fmt = tmp_path / "file" / "out", "csv"
    else:
        (tmp_path / "io.json").write_text(json.dumps({"A": {"signal_pin": 3}}))
        extra, fmt = ["--io", str(tmp_path / "io.json")], "urscript"
    path.write_text(json.dumps(data))
    r = run_cli("export", str(path), "--format", fmt, "--out", str(out), *extra)
    assert r.returncode == 1
    named = {"unwritable": out, "bad-io": tmp_path / "io.json"}.get(case, path)
    assert expect in r.stderr and str(named) in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["plan.json"]
        + (["file"] if case == "unwritable" else [])
        + (["io.json"] if case == "bad-io" else [])
    )


def test_an_export_never_replaces_a_file_it_did_not_write(box_plan: Path, tmp_path: Path) -> None:
    out = tmp_path / "cell"
    out.mkdir()
    (out / "arm_A.csv").write_text("the user's own file")
    r = run_cli("export", str(box_plan), "--format", "csv", "--out", str(out))
    assert r.returncode == 1 and "arm_A.csv" in r.stderr and "did not write" in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert (out / "arm_A.csv").read_text() == "the user's own file"
    assert sorted(p.name for p in out.iterdir()) == ["arm_A.csv"]


def test_two_exports_into_one_folder_never_mix(
    box_plan: Path, plan_data: dict, tmp_path: Path
) -> None:
    """The second export's set replaces the first's whole; the plan beside them and a
    file of the user's stay; the set's manifest carries the plan's id."""
    folder = tmp_path / "plan"
    folder.mkdir()
    for name in ("plan.json", "plan.html"):
        (folder / name).write_bytes((box_plan.parent / name).read_bytes())
    (folder / "notes.txt").write_text("mine")
    export_plan(folder / "plan.json", "mjcf", folder)
    assert (folder / "meshes").is_dir() and list(folder.glob("*.xml"))
    export_plan(folder / "plan.json", "urscript", folder)
    left = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if EXPORTS not in p.parts)
    assert left == ["arm_A.script", "arm_B.script", "notes.txt", "plan.html", "plan.json"]
    assert manifest(folder, EXPORTS) == {
        "plan_id": plan_data["plan_id"],
        "files": ["arm_A.script", "arm_B.script"],
    }
    assert json.loads((folder / "plan.json").read_text())["plan_id"] == plan_data["plan_id"]


def test_mjcf_gives_each_arm_its_own_tool(plan_data: dict, tmp_path: Path) -> None:
    # Arm B carries the 2F-85: its fingers slide on their joints and its TCP site sits at
    # the pads' centre, the jaws' length past the flange; arm A keeps its cup.
    data = json.loads(json.dumps(plan_data))
    cup = data["workcell"]["tools"]["A"]
    data["workcell"]["tools"]["B"] = ROBOTIQ_2F85.to_dict()
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    export_plan(path, "mjcf", tmp_path / "out", blueprint=REPO / "examples" / "box")
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "scene.xml"))
    joints = {model.joint(j).name for j in range(model.njnt)}
    assert {"B_fl", "B_fr"} <= joints and not {"A_fl", "A_fr"} & joints
    z = {a: model.site_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{a}_tcp")][2]
         for a in "AB"}  # fmt: skip
    assert z["B"] - z["A"] == pytest.approx(ROBOTIQ_2F85.length_m - cup["length_m"], abs=1e-9)


def test_a_release_waits_only_on_a_hold_still_kept(tmp_path: Path) -> None:
    # The box with a cup on A and jaws on B: B's hold of 'left' ends (B lets it go once
    # A holds 'back') long before A lets go of 'top', the last part, unheld. A hand-over
    # pairing that release with B's old hold made the programs meet them crossed.
    out = tmp_path / "box"
    r = run_cli("plan", "examples/box", "--units", "mm", "--tool", "A=suction,B=2f85",
                "--out", str(out), "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = run_cli("export", str(out / "plan.json"), "--format", "urscript", "--out",
                str(tmp_path / "urscript"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    progs = {a: parse((tmp_path / "urscript" / f"arm_{a}.script").read_text()) for a in "AB"}
    wiring = {("A", 0): ("B", 0), ("A", 1): ("B", 1), ("B", 0): ("A", 0), ("B", 1): ("A", 1)}
    done = simulate_io(progs, wiring)
    assert len(done) == sum(
        1 for p in progs.values() for name, _ in events(p) if name.startswith("handover")
    )


def _payloads(prog) -> list[tuple[str, str, float, np.ndarray]]:
    """Each ``set_payload`` of the main body: (the call before it, its part, kg, cog)."""
    out = []
    for (before, args), (name, values) in zip(prog.main, prog.main[1:], strict=False):
        if name == "set_payload":
            cog = np.array([float(v) for v in values[1].strip("[]").split(",")])
            out.append((before, args[0] if args else "", float(values[0]), cog))
    return out


@pytest.mark.parametrize("arm", ["A", "B"])
def test_urscript_sets_the_payload_the_arm_carries(
    programs: dict[str, str], plan_data: dict, arm: str
) -> None:
    """The cup alone (0.3 kg) at the start and after each let go; after each grip the
    cup and the part (its volume at the plan's density), their centre of gravity where
    the arm's forward kinematics puts the part's centroid: on its staging pose as it is
    picked, at its final pose when gripped home to hold the assembly."""
    from furniplan.robot import ArmKinematics, arm_model

    prog = parse(programs[arm])
    calls = _payloads(prog)
    assert calls[0][0] == "set_tcp" and calls[0][2] == pytest.approx(0.3)
    assert np.allclose(calls[0][3], [0.0, 0.0, 0.06])
    parts = {p["name"]: p for p in plan_data["parts"]}
    kin = ArmKinematics(arm_model("ur5"), np.array(plan_data["workcell"]["T_world_base"][arm]))
    picked: set[str] = set()
    evs = tool_events(plan_data, arm)
    assert [(b, p) for b, p, _, _ in calls[1:]] == [
        ("tool_on" if kind == "grip" else "tool_off", part) for _, kind, part in evs
    ]
    for (time_s, kind, part), (_, _, kg, cog) in zip(evs, calls[1:], strict=True):
        if kind == "ungrip":
            assert kg == pytest.approx(0.3) and np.allclose(cog, [0.0, 0.0, 0.06])
            continue
        part_kg = parts[part]["volume_m3"] * plan_data["density_kg_m3"]
        assert kg == pytest.approx(0.3 + part_kg)
        centroid = (kg * cog - 0.3 * np.array([0.0, 0.0, 0.06])) / part_kg
        world = kin.flange(plan_q(plan_data, arm, time_s)) @ np.append(centroid, 1.0)
        first = parts[part]["arm"] == arm and part not in picked
        pose = parts[part]["T_world_staged" if first else "T_world_final"]
        assert np.allclose(world[:3], np.array(pose)[:3, 3], atol=1e-6), (part, time_s)
        picked.add(part)
