"""Reach without planning (``robot/reach_models.py``) and the planner's refusals for
reach: the part, how far the arm falls short, and the UR models that would reach it
from the same bases. The example box is put out of reach by cell files whose bases
stand far apart."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import run_command

from furniplan.blueprint import load_assembly
from furniplan.cell import load_cell
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.robot import (
    ARM_NAMES,
    ArmKinematics,
    arm_model,
    default_workcell,
    face_poses,
    model_label,
    models_reaching_points,
    models_reaching_poses,
    models_text,
    reached,
)
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import plan_two_arm_assembly

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "examples" / "box"
AS_IS = PlanConfig(orientation="as-is", tools=(("A", "suction"), ("B", "suction")))


def ur5_cell(tmp_path: Path, x: float) -> Path:
    """A cell file of two UR5 on 0.25 m pedestals at (+-x, 0)."""
    path = tmp_path / f"ur5-{x:g}.yaml"
    path.write_text(
        "arms:\n"
        f"  A: {{model: ur5, base: [{x}, 0.0, 0.25]}}\n"
        f"  B: {{model: ur5, base: [{-x}, 0.0, 0.25]}}\n"
        "surface: {kind: floor}\n"
    )
    return path


@pytest.fixture(scope="module")
def box():
    assembly = load_assembly(BOX, units="mm")
    return assembly, plan_disassembly(assembly, AS_IS)


def _refusal(box, cell_file: Path) -> str:
    assembly, sequence = box
    with pytest.raises(NoPlanPossible) as caught:
        plan_two_arm_assembly(assembly, sequence, load_cell(cell_file), AS_IS)
    assert caught.value.part == sequence.assembly_order[0]
    return caught.value.reason


def test_a_part_beyond_the_reach_sphere_names_the_shortfall_and_bigger_models(box, tmp_path):
    reason = _refusal(box, ur5_cell(tmp_path, 1.3))
    first = box[1].assembly_order[0]
    match = re.search(
        rf"part '{first}' at its final pose is out of reach of both arms: its nearest point "
        r"is (\d\.\d\d) m from arm A's shoulder, beyond the (\d\.\d\d) m its tool tip "
        r"reaches \((\d+) mm short\)",
        reason,
    )
    assert match, reason
    far, reach, short = float(match[1]), float(match[2]), int(match[3])
    assert far > reach and abs((far - reach) * 1e3 - short) <= 10
    assert reach == pytest.approx(arm_model("ur5").reach_m(0.12), abs=0.005)
    assert "from the same bases a UR10, UR10e or UR12e would reach it" in reason


def test_a_part_no_model_reaches_from_the_bases_says_so(box, tmp_path):
    reason = _refusal(box, ur5_cell(tmp_path, 1.6))
    assert "no UR model reaches it from these bases" in reason, reason
    assert "cell suggest" in reason


def test_a_part_in_the_sphere_without_a_grasp_pose_names_the_flange_and_models(box, tmp_path):
    reason = _refusal(box, ur5_cell(tmp_path, 1.15))
    match = re.search(
        r"no grasp of its \d+ has an inverse-kinematics solution at both its final pose and "
        r"the start of its finishing path \(nearest: .*, the flange (\d\.\d\d) m from arm "
        r"[AB]'s shoulder, (\d+) mm beyond its reach of (\d\.\d\d) m\)",
        reason,
    )
    assert match, reason
    assert float(match[1]) > float(match[3])
    assert "a UR10, UR10e or UR12e would reach it" in reason


def test_the_cli_refuses_for_reach_with_exit_2_and_no_traceback(tmp_path, capsys):
    code = run_command(
        ["plan", str(BOX), "--units", "mm", "--cell", str(ur5_cell(tmp_path, 1.6)),
         "--orientation", "as-is", "--tool", "suction"]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2
    assert "No Plan Possible: part" in err and "out of reach" in err
    assert "Traceback" not in err


def test_reached_agrees_with_the_kinematics_ik():
    """At poses forward kinematics reaches and at random ones, with the maker's joint
    limits and narrower ones."""
    rng = np.random.default_rng(4)
    wc = default_workcell()
    base = wc.mount("A").T_world_base
    for model in (arm_model("ur5"), arm_model("ur10e").with_limits(
        [-1.0, -3.0, -1.0, -3.0, -3.0, -3.0], [1.0, 0.0, 1.0, 3.0, 3.0, 3.0]
    )):  # fmt: skip
        kin = ArmKinematics(model, base, wc.tool_of("A").T_flange_tcp)
        q = rng.uniform(model.lower_rad, model.upper_rad, (40, 6))
        poses = np.concatenate([kin.tcp(q), kin.tcp(q[:20]) + _shift(rng, 20)])
        expected = np.array([bool(kin.ik(T)) for T in poses])
        np.testing.assert_array_equal(reached(kin, poses), expected)
        assert expected[:40].all() and not expected[40:].all()


def _shift(rng, n):
    out = np.zeros((n, 4, 4))
    out[:, :3, 3] = rng.uniform(-1.5, 1.5, (n, 3))
    return out


def test_face_poses_point_into_the_faces_and_skip_the_one_on_the_floor(box):
    assembly, _ = box
    bottom = assembly.part("bottom")
    poses = face_poses(bottom, bottom.T_world_part)
    assert 0 < len(poses) < min(6, len(bottom.planar_faces))  # the floor face is left out
    for T in poses:
        np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
        # The TCP lies on the part's surface and its z axis points into the part.
        inside = T[:3, 3] + 0.002 * T[:3, 2]
        assert bottom.world_mesh.contains([inside])[0]
        assert T[2, 2] <= 0.5 + 1e-12  # no cup from below


def test_models_reaching_points_and_poses():
    wc = default_workcell()
    T = wc.mount("A").T_world_base
    target = np.array([[-0.6, 0.0, 0.1]])  # 1.1 m from A's base: beyond a UR5's reach
    mounts = {"A": (T, 0.12)}
    got = models_reaching_points(mounts, [target])
    assert got == tuple(
        n for n in ARM_NAMES
        if np.linalg.norm(target[0] - (T @ [0, 0, arm_model(n).d1, 1])[:3])
        <= arm_model(n).reach_m(0.12)
    )  # fmt: skip
    assert "ur5" not in got and "ur10" in got
    assert models_reaching_points(mounts, [target], skip=("ur10",))[0] != "ur10"
    down = np.eye(4)
    down[:3, :3] = np.diag([1.0, -1.0, -1.0])
    down[:3, 3] = target[0]
    posed = models_reaching_poses({"A": (T, wc.tool_of("A").T_flange_tcp)}, {"A": [down[None]]})
    assert "ur5" not in posed and "ur10" in posed and set(posed) <= set(got)


def test_models_text_lists_the_makers_names():
    assert models_text(("ur10", "ur10e")).startswith("from the same bases a UR10 or UR10e")
    assert model_label("ur16e") == "UR16e"
    assert "no UR model" in models_text(())


def test_a_pose_inside_the_sphere_without_ik_is_said_to_be_in_reach_but_not_at_its_angle():
    """The TCP over arm A's base axis pointing down: its wrist would stand on the axis,
    where no UR's wrist can be (it keeps d4 off it)."""
    from furniplan.grasps import Grasp
    from furniplan.two_arm import models_reaching_grasps, nearest_flange

    wc = default_workcell()
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = wc.shoulder_centre("A") + [0.0, 0.0, 0.3]
    grasps = {a: [Grasp(T, 0)] for a in wc.arm_names}
    assert not wc.kinematics("A").ik(T)
    text = nearest_flange([np.eye(4)], grasps, wc)
    assert "the flange 0.42 m from arm A's shoulder, within its reach of 0.95 m" in text, text
    assert "orientations the arm cannot take there" in text
    # No model reaches it from A's base (the wrist on the axis); those that do, from B's.
    tcp = wc.tool_of("B").T_flange_tcp
    expected = tuple(
        n for n in ARM_NAMES if n != "ur5"
        and ArmKinematics(arm_model(n), wc.mount("B").T_world_base, tcp).ik(T)
    )  # fmt: skip
    assert not any(
        ArmKinematics(arm_model(n), wc.mount("A").T_world_base, tcp).ik(T) for n in ARM_NAMES
    )
    assert models_reaching_grasps([np.eye(4)], grasps, wc) == expected and expected
