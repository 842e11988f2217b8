"""Plans of format 2.0, whose part frame had the world's axes, read into body frames.

The fixture is plan.json exactly as furniplan 2.0 wrote it for the shipped box,
planned turned onto its side (its sources named relative to the repository): its
meshes were turned with the assembly, so its grasps and part poses are in the
old part frame.
"""

from __future__ import annotations

import json
import lzma
from pathlib import Path

import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.check import check_two_arm_plan
from furniplan.cli import ExitCode, main
from furniplan.io.plan_json import plan_from_dict, plan_to_dict, read_plan
from furniplan.plan import PLAN_FORMAT_VERSION
from furniplan.robot.workcell import default_workcell

ROOT = Path(__file__).resolve().parents[1]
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
