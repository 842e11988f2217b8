"""Real size: ``--scale`` enlarges the model and plan.json keeps it, so every command
that reads the plan again loads the meshes at that size; ``--density`` sets the
parts' masses (payload, the simulator); a vacuum cup's holding model."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import TINY, write_stl_folder
from conftest import run_command as run

from furniplan.cli import ExitCode
from furniplan.grasps import G_M_S2, SuctionHold, cup_load
from furniplan.io import load_plan_and_assembly
from furniplan.robot import VacuumTool


@pytest.fixture
def tiny(tmp_path):
    return write_stl_folder(tmp_path / "tiny", TINY)


def test_a_scaled_plan_reads_back_at_its_scale(tiny, tmp_path, no_command_deadline):
    out = tmp_path / "out"
    argv = ["plan", str(tiny), "--units", "mm", "--scale", "2", "--density", "350"]
    assert run([*argv, "--no-arms", "--quiet", "--out", str(out)]) == ExitCode.OK
    raw = json.loads((out / "plan.json").read_text())
    assert raw["scale"] == {"units_in_file": "mm", "m_per_unit": 0.001, "factor": 2.0}
    assert raw["density_kg_m3"] == 350.0
    plan, assembly = load_plan_and_assembly(out / "plan.json")
    assert plan.blueprint_scale == assembly.scale == 2.0
    base = assembly.part("base")
    np.testing.assert_allclose(np.ptp(base.world_axes_vertices, axis=0), [0.4, 0.4, 0.04])
    assert base.volume_m3 == pytest.approx(0.4 * 0.4 * 0.04)


def test_inspect_reads_the_model_at_its_scale(tiny, capsys, no_command_deadline):
    assert run(["inspect", str(tiny), "--units", "mm", "--scale", "2.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    text = json.dumps(report)
    assert "0.5" in text  # the 200 mm base is 0.5 m across at 2.5 times


@pytest.mark.parametrize("value", ["0", "-1", "nan", "1000", "two"])
def test_a_bad_scale_is_refused_with_its_range(tiny, value, capsys):
    assert run(["plan", str(tiny), "--units", "mm", "--scale", value]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "--scale" in err and "from 0.01 to 100" in err


@pytest.mark.parametrize("value", ["0", "10000", "nan"])
def test_a_bad_density_is_refused_with_its_range(tiny, value, capsys):
    assert run(["plan", str(tiny), "--units", "mm", "--density", value]) == ExitCode.INPUT
    assert "kg/m³, from 50 to 3000" in capsys.readouterr().err


def test_a_part_too_heavy_for_every_arm_is_refused_with_its_mass(tiny, capsys, no_command_deadline):
    """At 3 times and 3000 kg/m³ the base weighs 0.6 × 0.6 × 0.06 m³ × 3000 = 64.8 kg."""
    argv = ["plan", str(tiny), "--units", "mm", "--scale", "3", "--density", "3000"]
    assert run(argv) == ExitCode.NO_PLAN
    out = " ".join(capsys.readouterr())  # the reason goes to stderr
    assert "'base' weighs 64.80 kg (at 3000 kg/m³)" in out and "payload" in out


def test_the_simulator_weighs_the_parts_at_the_plans_density():
    import trimesh

    from furniplan.sim import Frozen, PartBody, SceneOptions, build_scene, ur_geometry

    piece = trimesh.creation.box(extents=(0.1, 0.2, 0.02))
    body = [PartBody("panel", (piece,), np.eye(4))]
    masses = []
    for density in (700.0, 350.0):
        options = SceneOptions(density_kg_m3=density)
        scene = build_scene({}, ur_geometry("ur5"), body, Frozen({}), options)
        masses.append(float(scene.model.body_mass[1:].sum()))
    assert masses[0] == pytest.approx(0.1 * 0.2 * 0.02 * 700.0, rel=1e-6)
    assert masses[1] == pytest.approx(masses[0] / 2.0, rel=1e-9)


# ---- the vacuum cup's holding model ---------------------------------------------------

CUP = VacuumTool(cup_diameter_m=0.03)
HOLD = SuctionHold()
DOWN = np.diag([1.0, -1.0, -1.0, 1.0])  # the TCP's z (into the part) pointing down


def test_a_cup_pulls_vacuum_times_its_area():
    assert HOLD.pull_n(CUP) == pytest.approx(60e3 * math.pi * 0.015**2)


def test_a_part_hanging_under_the_cup_needs_its_weight_times_the_safety_factor():
    """The cup on the top face, the centre of mass 9 mm straight below it."""
    load = cup_load(CUP, HOLD, DOWN, np.array([0.0, 0.0, 0.009]), np.array([0, 0, G_M_S2]))
    assert load.need_n == pytest.approx(1.5 * G_M_S2)
    assert load.ratio == pytest.approx(1.5 * G_M_S2 / HOLD.pull_n(CUP))


def test_pushing_the_part_away_from_the_cup_costs_no_pull():
    """Pressing a part down into its place: the cup pushes on it, the vacuum is not used."""
    push = np.array([0.0, 0.0, -30.0])
    load = cup_load(CUP, HOLD, DOWN, np.array([0.0, 0.0, 0.009]), push)
    assert load.need_n == pytest.approx(0.0)


def test_a_side_load_uses_the_lips_friction_and_peels_the_cup():
    """The same weight held with the cup on a side face: shear over μ, plus the peel of
    the weight's moment about the cup's centre (9 mm lever) over the cup's radius."""
    side = np.eye(4)
    side[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # TCP z along +x
    load = cup_load(CUP, HOLD, side, np.array([0.0, 0.0, 0.009]), np.array([0, 0, G_M_S2]))
    expected = 1.5 * (G_M_S2 / 0.5 + G_M_S2 * 0.009 / 0.015)
    assert load.need_n == pytest.approx(expected)
    assert load.ratio > 1.5 * G_M_S2 / HOLD.pull_n(CUP)


def test_a_slower_timing_divides_the_accelerations_share_of_the_load():
    """A real UR5 carrying a 1 kg part along a timed joint path: timed twice as slowly,
    the load above the one at rest is a quarter (the part's acceleration is)."""
    from furniplan.grasps import CarriedPart, path_loads
    from furniplan.robot import ArmKinematics, arm_model

    kin = ArmKinematics(arm_model("ur5"), np.eye(4), CUP.T_flange_tcp)
    s = np.linspace(0.0, 1.0, 41)
    q = np.outer(s, [0.6, -0.4, 0.5, -0.3, 0.4, 0.2]) + np.array([0, -1.2, 1.4, -1.8, -1.57, 0])
    times = 1.5 * (3 * s**2 - 2 * s**3) ** 0.5 + s  # strictly increasing, accelerating
    part = CarriedPart(1.0, np.array([0.0, 0.0, 0.009]))
    rest, fast = path_loads(kin, CUP, HOLD, part, (times, q))
    rest_again, slow = path_loads(kin, CUP, HOLD, part, (2.0 * times, q))
    assert rest.need_n == pytest.approx(rest_again.need_n)
    gained_fast = fast.need_n - rest.need_n
    gained_slow = slow.need_n - rest.need_n
    assert gained_fast.max() > 0.1
    # The load is convex in the force: a quarter of the acceleration, at most a quarter.
    assert np.all(gained_slow <= gained_fast / 4.0 + 1e-9)


def test_the_loads_of_a_path_are_each_samples_load_number_for_number():
    """``cup_loads`` over k samples at once gives each sample's ``cup_load`` exactly."""
    from furniplan.grasps import cup_loads

    rng = np.random.default_rng(3)
    T = np.tile(np.eye(4), (50, 1, 1))
    for k in range(50):
        T[k, :3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    forces, com = rng.normal(size=(50, 3)) * 20.0, np.array([0.01, -0.02, 0.009])
    many = cup_loads(CUP, HOLD, T, com, forces)
    for k in range(50):
        one = cup_load(CUP, HOLD, T[k], com, forces[k])
        assert (one.ratio, one.need_n, one.pull_n) == (many.ratio[k], many.need_n[k], many.pull_n)


@pytest.fixture(scope="module")
def vacuum_plan(tmp_path_factory):
    """The tiny assembly planned with the cups at 60 kPa."""
    folder = write_stl_folder(tmp_path_factory.mktemp("tiny"), TINY)
    out = tmp_path_factory.mktemp("plan")
    argv = ["plan", str(folder), "--units", "mm", "--vacuum", "60", "--quiet", "--out", str(out)]
    assert run(argv) == ExitCode.OK
    from furniplan import deadline

    deadline.stop()
    return out / "plan.json"


def test_a_plan_with_a_vacuum_holds_every_part_all_along(vacuum_plan, capsys):
    from furniplan.check import check_plan_file

    assert json.loads(vacuum_plan.read_text())["vacuum_kpa"] == 60.0
    assert check_plan_file(vacuum_plan).ok
    assert run(["validate", str(vacuum_plan), "--json"]) == ExitCode.OK
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["cup_loads"]
    assert all(load["ratio"] <= 1.0 for load in report["cup_loads"])


def test_a_plan_whose_cups_would_not_hold_is_not_validated(vacuum_plan, tmp_path, capsys):
    """The same plan claiming a 5 kPa vacuum: its cups pull a twelfth as hard."""
    bad = json.loads(vacuum_plan.read_text())
    bad["vacuum_kpa"] = 5.0
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(bad))
    assert run(["validate", str(path), "--blueprint", bad["source_abs"]]) == ExitCode.INVALID
    out = capsys.readouterr().out
    assert "not validated: suction" in out and "at 5 kPa" in out


def test_without_a_vacuum_an_overloaded_cup_is_a_warning(vacuum_plan, tmp_path, capsys):
    heavy = json.loads(vacuum_plan.read_text())
    heavy["vacuum_kpa"], heavy["density_kg_m3"] = None, 3000.0
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(heavy))
    code = run(["validate", str(path), "--blueprint", heavy["source_abs"]])
    out = capsys.readouterr().out
    assert code == ExitCode.OK and "warning: suction" in out and "at 60 kPa" in out


def test_a_vacuum_too_weak_at_every_sampled_cup_point_is_no_proof(
    tiny, capsys, no_command_deadline
):
    """At 5 kPa a 30 mm cup pulls 3.5 N; the 1.2 kg base needs 18 N: no sampled point
    holds it, but a point between them is not ruled out: exit 3, not 2."""
    argv = ["plan", str(tiny), "--units", "mm", "--vacuum", "5", "--density", "1500"]
    assert run([*argv, "--tool", "suction:30", "--quiet"]) == ExitCode.TIMEOUT
    err = capsys.readouterr().err
    assert "need more than the 30 mm cup's 4 N" in err and "not proven" in err


def test_the_checker_finds_where_a_cup_would_let_go(vacuum_plan, tmp_path):
    """The independent checker weighs the cups on its own: the plan as made holds, the
    same plan at 5 kPa does not, and it says where."""
    from furniplan.check import check_plan_file

    bad = json.loads(vacuum_plan.read_text())
    bad["vacuum_kpa"] = 5.0
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(bad))
    result = check_plan_file(path, Path(bad["source_abs"]))
    cups = [p for p in result.problems if "cup would let" in p]
    assert not result.ok and cups and "the vacuum of 5 kPa pulls" in cups[0]


def test_a_plan_from_before_tools_were_recorded_weighs_its_one_cup(vacuum_plan):
    """A 1.0 file names no tool per arm, only the workcell's cup: its loads are that
    cup's."""
    from old_plans import as_written_by

    from furniplan.blueprint import load_assembly
    from furniplan.io import plan_from_dict
    from furniplan.sim.cup_loads import cup_loads

    raw = json.loads(vacuum_plan.read_text())
    old = plan_from_dict(as_written_by("1.0", raw))
    assembly = load_assembly(Path(raw["source_abs"]), units="mm")
    loads = cup_loads(old, assembly)
    assert loads and {x.cup for x in loads} == {"30 mm cup"}
