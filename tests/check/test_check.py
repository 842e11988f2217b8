"""``furniplan check plan.json``: the independent check as a user command.

It passes a shipped plan (the box, written by furniplan 2.0, so an old format
too), names the fault of a corrupted copy (a part off its final pose, an arm
driven into a placed part) with exit 4, refuses a file it cannot
read with exit 1 and a message, and stays independent of the planner: its
modules import none of furniplan's planners, and importing it loads none.
"""

from __future__ import annotations

import json
import lzma
import subprocess
import sys
from pathlib import Path

import coal
import numpy as np
import pytest
from conftest import run_command
from test_layers import EDGES

from furniplan.check import arms_of, joint_problems
from furniplan.cli import ExitCode
from furniplan.geometry import bvh
from furniplan.io import load_plan_and_assembly
from furniplan.plan import Segment

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"

PLANNERS = (
    "furniplan.sequence", "furniplan.two_arm", "furniplan.motion",
    "furniplan.robot", "furniplan.grasps", "furniplan.staging", "furniplan.sim",
    "furniplan.pipeline",
)  # fmt: skip
"""Packages ``furniplan.check`` may not import: the planners (sequence search, two-arm
planning, motion planning, grasp search, staging), the planner's robot model and the
MuJoCo replay, whose verdicts the check is to confirm on its own path."""

DATA_MODULES = ("furniplan.sequence.plan", "furniplan.grasps.grasp")
"""The plan's own data types (``Plan`` holds a ``DisassemblyPlan`` and ``Grasp``s):
loaded with the plan reader, never imported by the check itself."""


def _under(module: str, packages: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)


def test_the_check_imports_no_planner():
    direct = sorted(
        f"{e.source}:{e.line} imports {e.target}"
        for e in EDGES
        if e.source.startswith("furniplan.check") and _under(e.target, PLANNERS)
    )
    assert not direct, "furniplan.check imports planner modules:\n" + "\n".join(direct)


def test_running_the_check_loads_no_planner():
    """Imported as the command imports it, the check loads only the plan's data types
    of the planner packages (their ``__init__`` files import nothing)."""
    code = (
        "import sys, furniplan.check, furniplan.cli.plan_file_commands\n"
        "print('\\n'.join(sorted(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = [m for m in out.stdout.split() if _under(m, PLANNERS)]
    bad = [m for m in loaded if m not in DATA_MODULES and m not in PLANNERS]
    assert not bad, f"furniplan.check loads planner modules: {bad}"


@pytest.fixture
def shipped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The shipped plan, in a temporary folder; run from the repository, where its
    blueprint path (a 2.0 plan's: relative to the folder it was made in) points."""
    path = tmp_path / "plan.json"
    path.write_bytes(lzma.decompress(SHIPPED.read_bytes()))
    monkeypatch.chdir(ROOT)
    return path


def test_a_shipped_plan_checks_ok(shipped, capsys):
    assert run_command(["check", str(shipped)]) == ExitCode.OK
    assert "OK" in capsys.readouterr().out


def test_a_part_whose_final_pose_moved_5_mm_is_invalid(shipped, capsys):
    data = json.loads(shipped.read_text())
    path = data["disassembly"]["paths"][-1]  # the part placed first
    poses = np.asarray(path["removal_poses"], dtype=float)
    poses[:, 0, 3] += 0.005
    path["removal_poses"] = poses.tolist()
    shipped.write_text(json.dumps(data))
    assert run_command(["check", str(shipped), "--json"]) == ExitCode.INVALID
    out = capsys.readouterr().out
    verdict = json.loads(out[out.index("{") :])
    assert not verdict["ok"]
    part = path["part"]
    named = [p for p in verdict["problems"] if repr(part) in p]
    assert any("5.000 mm" in p and "final pose" in p for p in named), verdict["problems"]
    assert any("finishing path" in p for p in named), verdict["problems"]


def arm_hits(plan_path: Path, arm: str, q: np.ndarray, parts: list[str]) -> set[tuple[str, str]]:
    """(arm shape, part) pairs that collide, in the checker's own model (its arm's
    shapes slimmed by the 1 mm it tolerates, each part's mesh at its final pose), with
    ``arm`` at configuration ``q`` (6,)."""
    plan, assembly = load_plan_and_assembly(plan_path)
    assert plan.disassembly is not None
    model = arms_of(plan, plan.tool_length_m, plan.cup_diameter_m)[arm]
    shapes = model.shapes(model.frames_many(q[None]), np.zeros(1), 1.0e-3)
    found = set()
    for part in parts:
        T = plan.disassembly.T_world_assembly @ assembly.part(part).T_world_part
        at = coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
        mesh = bvh(assembly.part(part).mesh)
        for s in shapes:
            if coal.collide(s.slim, s.pose(0), mesh, at, coal.CollisionRequest(),
                            coal.CollisionResult()):  # fmt: skip
                found.add((s.name, part))
    return found


def test_an_arm_moved_into_a_placed_part_is_named(shipped, capsys):
    # Step 4 ends with arm A's transit from the left side, just placed, to hold the
    # top: halfway along it, its shoulder lifted 0.5 rad more drives the wrist down
    # into the top, placed at step 2 (and too fast for the joint, a second fault).
    data = json.loads(shipped.read_text())
    step = data["steps"][4]
    seg = [s for s in step["segments"] if s["arm"] == "A" and s["kind"] == "transit"][-1]
    row = len(seg["q_rad"]) // 2
    q = np.array(seg["q_rad"][row], dtype=float)
    placed = [s["part"] for s in data["steps"][:5]]
    assert arm_hits(shipped, "A", q, placed) == set()
    q[1] += 0.5
    hit = arm_hits(shipped, "A", q, placed)
    assert hit and {part for _, part in hit} == {"top"}, hit
    seg["q_rad"][row] = q.tolist()
    shipped.write_text(json.dumps(data))
    assert run_command(["check", str(shipped), "--json"]) == ExitCode.INVALID
    out = capsys.readouterr().out
    problems = json.loads(out[out.index("{") :])["problems"]
    named = [p for p in problems if p.startswith("arm A ") and "hits part 'top'" in p]
    assert named, problems
    assert any(p.split()[2] in {shape for shape, _ in hit} for p in named), problems


def test_a_joint_past_its_limit_or_too_fast_is_named():
    times = np.array([0.0, 1.0, 1.01])
    q = np.zeros((3, 6))
    q[1, 2] = 3.3  # the elbow turns ±π at most
    q[2, 2] = 3.0  # ... and at most π rad/s
    found = joint_problems({"A": [Segment("A", "transit", times, q)]})
    assert any("arm A joint 3 at 3.300 rad, past its limit" in p for p in found), found
    assert any("arm A joint 3 moves at" in p and "rad/s" in p for p in found), found
    assert joint_problems({"A": [Segment("A", "transit", times, np.zeros((3, 6)))]}) == []


@pytest.mark.parametrize(
    ("text", "says"),
    [(None, "no such plan file"), ("{not json", "not a readable JSON plan")],
)
def test_a_file_it_cannot_read_is_a_clear_error(tmp_path, capsys, text, says):
    path = tmp_path / "plan.json"
    if text is not None:
        path.write_text(text)
    assert run_command(["check", str(path)]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert str(path) in err.replace("\n", "") and says in err
    assert "Traceback" not in err


def test_an_arm_through_a_cell_obstacle_is_named(shipped, capsys):
    # The cell record's obstacles stand in the replay: a fence far from the arms
    # changes nothing; a box where arm A's wrist passes mid-transit is a fault.
    data = json.loads(shipped.read_text())
    seg = [s for s in data["steps"][4]["segments"] if s["arm"] == "A" and s["kind"] == "transit"]
    q = np.array(seg[-1]["q_rad"][len(seg[-1]["q_rad"]) // 2], dtype=float)
    plan, _ = load_plan_and_assembly(shipped)
    arm = arms_of(plan, plan.tool_length_m, plan.cup_diameter_m)["A"]
    flange = arm.frames_many(q[None])[0, 6][:3, 3]
    far = {"name": "fence", "centre_m": [3.0, 3.0, 0.5], "size_m": [0.1, 2.0, 1.0]}
    data["workcell"]["cell"] = {"obstacles": [far]}
    shipped.write_text(json.dumps(data))
    assert run_command(["check", str(shipped)]) == ExitCode.OK
    box = {"name": "column", "centre_m": flange.tolist(), "size_m": [0.1, 0.1, 0.1], "yaw_deg": 30}
    data["workcell"]["cell"] = {"obstacles": [far, box]}
    shipped.write_text(json.dumps(data))
    capsys.readouterr()
    assert run_command(["check", str(shipped), "--json"]) == ExitCode.INVALID
    out = capsys.readouterr().out
    problems = json.loads(out[out.index("{") :])["problems"]
    assert any(p.startswith("arm A ") and "obstacle 'column'" in p for p in problems), problems
    assert not any("fence" in p for p in problems), problems


def _inside(points: np.ndarray, shape, T: np.ndarray, slack: float) -> np.ndarray:
    """(n,) whether each world point lies within ``slack`` of the planner's ``shape``
    posed at ``T``."""
    local = (points - T[:3, 3]) @ T[:3, :3]
    if shape.kind == "box":
        return np.all(np.abs(local) <= np.asarray(shape.half_extents) + slack, axis=1)
    h, r = shape.half_length_m, shape.radius_m
    if shape.kind == "capsule":
        z = np.clip(local[:, 2], -h, h)
        return np.linalg.norm(local - np.c_[0 * z, 0 * z, z], axis=1) <= r + slack
    radial = np.linalg.norm(local[:, :2], axis=1)
    return (radial <= r + slack) & (np.abs(local[:, 2]) <= h + slack)


@pytest.mark.parametrize("model", ["ur5", "ur5e", "ur10e"])
def test_the_checker_s_arm_lies_within_the_planner_s(model: str) -> None:
    """The checker's capsules are slimmer than the planner's shapes everywhere, so a
    plan the planner keeps clear is never accused for a touch of its margin: every
    point of the checker's links lies within 1 mm of one of the planner's."""
    from furniplan.check import Arm
    from furniplan.robot import ArmCollisionModel, ArmKinematics, VacuumTool, arm_model

    planner = ArmCollisionModel(ArmKinematics(arm_model(model)), VacuumTool())
    checker = Arm("A", np.eye(4), VacuumTool().length_m, 0.015, model)
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(40, 6))
    shapes = checker.shapes(checker.frames_many(q), np.zeros(len(q)), 0.0)
    # Points on each link capsule's surface, in its frame (z along its axis).
    u = rng.normal(size=(400, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for s in shapes:
        if s.name not in ("upper_arm", "forearm", "wrist", "wrist2"):
            continue
        r, half = s.geom.radius, s.geom.halfLength
        for i in range(len(q)):
            local = r * u + np.c_[np.zeros((400, 2)), np.where(u[:, 2] >= 0, half, -half)]
            world = local @ s.R[i].T + s.c[i]
            T = planner.pose(q[i])
            covered = np.zeros(len(world), dtype=bool)
            for k, shape in enumerate(planner.shapes):
                if 1 <= shape.link <= 6:
                    covered |= _inside(world, shape, T[k], 1e-3)
            assert covered.all(), (s.name, q[i], world[~covered][:3])
