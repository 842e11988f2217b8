"""UR arm models, forward and inverse kinematics, branches and joint limits."""

from __future__ import annotations

import numpy as np
import pytest
import ur_analytic_ik
from hypothesis import given, settings
from hypothesis import strategies as st

from furniplan.errors import ConfigError
from furniplan.motion import ur_ik
from furniplan.robot import (
    ARM_NAMES,
    ArmKinematics,
    VacuumTool,
    arm_model,
    branch_of,
    branch_signs,
    dh_frames,
    dh_link_constants,
    wrap_to_limits,
)

TWO_PI = 2.0 * np.pi


def _mounted(name: str) -> ArmKinematics:
    """An arm on a tilted, shifted base with the vacuum tool: exercises every frame."""
    c, s = np.cos(0.7), np.sin(0.7)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = [0.4, -0.2, 0.25]
    return ArmKinematics(arm_model(name), T, VacuumTool().T_flange_tcp)


def _generic(model_name: str, n: int, seed: int) -> np.ndarray:
    """n random configurations within the limits and away from the three singularities."""
    model = arm_model(model_name)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        q = rng.uniform(model.lower_rad, model.upper_rad)
        wrist = dh_frames(model, q)[5, :3, 3]
        radial = np.cos(q[0]) * wrist[0] + np.sin(q[0]) * wrist[1]
        if abs(np.sin(q[4])) > 0.1 and 0.1 < abs(q[2]) < np.pi - 0.1 and abs(radial) > 0.02:
            out.append(q)
    return np.array(out)


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % TWO_PI - np.pi)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_dh_chain_matches_ur_analytic_ik_forward_kinematics(name: str) -> None:
    model = arm_model(name)
    solver = getattr(ur_analytic_ik, name)
    q = np.random.default_rng(1).uniform(-TWO_PI, TWO_PI, (50, 6))
    frames = dh_frames(model, q)
    assert frames.shape == (50, 7, 4, 4)
    for k in range(50):
        np.testing.assert_allclose(frames[k, 6], solver.forward_kinematics(*q[k]), atol=1e-12)
    np.testing.assert_allclose(frames[:, 0], np.broadcast_to(np.eye(4), (50, 4, 4)))


def test_ur5_dh_parameters_are_the_published_ones() -> None:
    m = arm_model("ur5")
    assert (m.d1, m.a2, m.a3, m.d4, m.d5, m.d6) == (
        0.089159,
        -0.425,
        -0.39225,
        0.10915,
        0.09465,
        0.0823,
    )
    np.testing.assert_allclose(m.max_speed_rad_s, np.pi)
    assert np.all(m.max_accel_rad_s2 > 0)


def test_zero_configuration_stretches_along_minus_x() -> None:
    m = arm_model("ur5")
    flange = dh_frames(m, np.zeros(6))[6, :3, 3]
    assert flange[0] == pytest.approx(m.a2 + m.a3)
    assert flange[1] == pytest.approx(-(m.d4 + m.d6))
    assert flange[2] == pytest.approx(m.d1 - m.d5)


def test_unknown_arm_model_lists_valid_names() -> None:
    with pytest.raises(ConfigError) as err:
        arm_model("ur99")
    for name in ("ur3", "ur5", "ur5e", "ur10e"):
        assert name in str(err.value)
    assert arm_model(" UR5 ").name == "ur5"


def test_joint_limits() -> None:
    m = arm_model("ur5")
    np.testing.assert_allclose(m.upper_rad, [TWO_PI, TWO_PI, np.pi, TWO_PI, TWO_PI, TWO_PI])
    np.testing.assert_allclose(m.lower_rad, -m.upper_rad)
    assert m.within_limits(np.zeros(6))
    assert not m.within_limits(np.array([0, 0, 3.2, 0, 0, 0]))
    assert not m.within_limits(np.array([0, 0, 0, 0, 0, -6.3]))
    with pytest.raises(ValueError):
        m.upper_rad[0] = 1.0


@pytest.mark.parametrize("name", ["ur5", "ur10e", "ur3"])
def test_ik_round_trip_every_branch(name: str) -> None:
    kin = _mounted(name)
    qs = _generic(name, 150, seed=2)
    poses = kin.tcp(qs)
    for q, T in zip(qs, poses, strict=True):
        sols = kin.ik(T, q_ref=q)
        assert 1 <= len(sols) <= 8
        assert len({s.branch for s in sols}) == len(sols)
        for s in sols:
            assert kin.model.within_limits(s.q)
            np.testing.assert_allclose(kin.tcp(s.q), T, atol=1e-6)
            assert s.branch == branch_of(kin.model, s.q)
        # The configuration we started from is one of the branches, unwrapped.
        np.testing.assert_allclose(sols[0].q, q, atol=1e-6)
        assert sols[0].branch == branch_of(kin.model, q)


def test_generic_pose_has_eight_branches() -> None:
    kin = _mounted("ur5")
    q = np.array([0.3, -1.2, 1.4, -1.6, -1.3, 0.4])
    sols = kin.ik(kin.tcp(q))
    assert len(sols) == 8
    assert {(b.shoulder, b.elbow, b.wrist) for b in (s.branch for s in sols)} == {
        (a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)
    }


def test_unreachable_pose_has_no_solution() -> None:
    kin = _mounted("ur5")
    T = np.eye(4)
    T[:3, 3] = kin.T_world_base[:3, 3] + [3.0, 0.0, 0.0]
    assert kin.ik(T) == []
    assert kin.ik_closest(T, np.zeros(6)) is None


def test_branch_labels_stay_put_along_a_smooth_motion() -> None:
    kin = _mounted("ur5")
    q0 = np.array([0.3, -1.2, 1.4, -1.6, -1.3, 0.4])
    q1 = np.array([0.9, -0.8, 1.0, -2.0, -0.9, 1.5])
    path = np.linspace(q0, q1, 60)
    signs = branch_signs(kin.model, path)
    assert np.all(signs == signs[0])
    # Following the TCP with same-branch IK reproduces the joint path.
    q = q0
    for target in path[1:]:
        nxt = kin.ik_closest(kin.tcp(target), q, same_branch=True)
        assert nxt is not None
        np.testing.assert_allclose(nxt, target, atol=1e-6)
        q = nxt


def test_branch_flips_across_the_elbow_singularity() -> None:
    m = arm_model("ur5")
    bent = branch_of(m, np.array([0.3, -1.2, 0.2, -1.6, -1.3, 0.4]))
    other = branch_of(m, np.array([0.3, -1.2, -0.2, -1.6, -1.3, 0.4]))
    assert bent.elbow == 1 and other.elbow == -1
    assert (bent.shoulder, bent.wrist) == (other.shoulder, other.wrist)


def test_ik_closest_prefers_the_reference_and_unwraps_angles() -> None:
    kin = _mounted("ur5")
    q = np.array([0.3 - TWO_PI, -1.2, 1.4, -1.6 + TWO_PI, -1.3, 0.4 - TWO_PI])
    assert kin.model.within_limits(q)
    got = kin.ik_closest(kin.tcp(q), q)
    assert got is not None
    np.testing.assert_allclose(got, q, atol=1e-6)
    # Near the same reference but asking from zero, the principal angles come back.
    got0 = kin.ik_closest(kin.tcp(q), np.array([0.3, -1.2, 1.4, -1.6, -1.3, 0.4]))
    assert got0 is not None
    np.testing.assert_allclose(got0, q - [-TWO_PI, 0, 0, TWO_PI, 0, -TWO_PI], atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(
    q=st.lists(st.floats(-12.0, 12.0), min_size=6, max_size=6),
    ref=st.lists(st.floats(-6.0, 6.0), min_size=6, max_size=6),
)
def test_wrap_to_limits_picks_the_closest_equivalent(q: list[float], ref: list[float]) -> None:
    m = arm_model("ur5")
    out = wrap_to_limits(m, q, ref)
    assert out is not None
    assert m.within_limits(out)
    np.testing.assert_allclose(_angle_diff(out, np.array(q)), 0.0, atol=1e-9)
    for k in range(6):
        for shift in (-2, -1, 1, 2):
            alt = out[k] + shift * TWO_PI
            if m.lower_rad[k] <= alt <= m.upper_rad[k]:
                assert abs(out[k] - ref[k]) <= abs(alt - ref[k]) + 1e-9


def test_tool_centre_point_is_the_cup_face() -> None:
    tool = VacuumTool()
    kin = _mounted("ur5")
    q = np.array([0.3, -1.2, 1.4, -1.6, -1.3, 0.4])
    flange, tcp = kin.flange(q), kin.tcp(q)
    np.testing.assert_allclose(tcp[:3, :3], flange[:3, :3])
    np.testing.assert_allclose(tcp[:3, 3], flange[:3, 3] + 0.12 * flange[:3, 2], atol=1e-12)
    assert tool.length_m == 0.12 and tool.cup_diameter_m == 0.03
    T_base_tcp = np.linalg.inv(kin.T_world_base) @ tcp
    expected = ur_analytic_ik.ur5.forward_kinematics_with_tcp(*q, tool.T_flange_tcp)
    np.testing.assert_allclose(T_base_tcp, expected, atol=1e-12)
    # The cup's end face is the TCP.
    name, radius, _z0, z1 = tool.collision_cylinders()[-1]
    assert (name, radius, z1) == ("tool_cup", 0.015, 0.12)


def test_link_frames_follow_the_base_pose() -> None:
    kin = _mounted("ur10e")
    q = np.array([0.1, -0.5, 0.9, 0.3, 1.1, -0.2])
    np.testing.assert_allclose(
        kin.link_frames(q), kin.T_world_base @ dh_frames(kin.model, q), atol=1e-12
    )
    np.testing.assert_allclose(kin.link_frames(q)[0], kin.T_world_base)
    batch = kin.link_frames(np.stack([q, q]))
    assert batch.shape == (2, 7, 4, 4)


@pytest.mark.parametrize("name", ["ur5", "ur10e", "ur3e"])
def test_reach_bounds_sampled_flange_and_tcp_distances(name: str) -> None:
    m = arm_model(name)
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (40000, 6))
    frames = dh_frames(m, q)
    flange = frames[:, 6, :3, 3] - [0, 0, m.d1]
    tcp = flange + 0.12 * frames[:, 6, :3, 2]
    for points, tool in ((flange, 0.0), (tcp, 0.12)):
        dist = np.linalg.norm(points, axis=1)
        assert dist.max() <= m.reach_m(tool) + 1e-9
        assert dist.max() >= 0.97 * m.reach_m(tool)
    assert m.reach_m() > m.nominal_reach_m  # data sheets measure from joint 1's axis


@pytest.mark.parametrize("name", ARM_NAMES)
def test_compiled_ik_finds_every_solution_of_ur_analytic_ik(name: str) -> None:
    # The closed form of the kernels against the library, on any configurations
    # (singular ones too): the same solutions, and none of its own.
    model = arm_model(name)
    C = np.ascontiguousarray(dh_link_constants(model))
    rng = np.random.default_rng(5)
    out = np.empty((8, 6))
    solver = getattr(ur_analytic_ik, model.name)
    for q in rng.uniform(-np.pi, np.pi, size=(300, 6)):
        T = np.ascontiguousarray(dh_frames(model, q)[6])
        n = ur_ik(T, C, out)
        ours = out[:n]
        theirs = np.array(solver.inverse_kinematics(T)).reshape(-1, 6)
        assert n <= len(theirs)
        for s in ours:
            np.testing.assert_allclose(dh_frames(model, s)[6], T, atol=1e-9)
        if abs(np.sin(q[4])) > 1e-6:  # off the wrist singularity: all of them
            assert n == len(theirs)
            for s in theirs:
                assert _angle_diff(ours, s).max(axis=1).min() < 1e-6


@pytest.mark.parametrize("name", ["ur5", "ur10e"])
def test_ik_on_branch_is_ik_filtered_by_branch(name: str) -> None:
    kin = _mounted(name)
    rng = np.random.default_rng(6)
    for q in _generic(name, 100, seed=7):
        T = kin.tcp(q)
        q_ref = q + rng.normal(0.0, 0.3, 6)
        sols = kin.ik(T, q_ref)
        for branch in {s.branch for s in sols} | {branch_of(kin.model, -q)}:
            on = [s.q for s in sols if s.branch == branch]
            got = kin.ik_on_branch(T, branch, q_ref)
            if not on:
                assert got is None
                continue
            assert got is not None
            np.testing.assert_allclose(got, on[0], atol=1e-9)
