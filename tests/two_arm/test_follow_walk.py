"""``follow``'s compiled walk against the Python walk it replaced: on random tool
paths of both real arms (lines, turns, some out of reach or through singularities),
the same configurations to the bit, the same reached poses and the same reasons."""

from __future__ import annotations

from collections import Counter

import numpy as np
from scipy.spatial.transform import Rotation

from furniplan.robot import ArmKinematics, branch_of, default_workcell
from furniplan.two_arm import follow

_MAX_JOINT_STEP_RAD = 0.05
_MAX_HALVINGS = 8


def _log(R):
    cos = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    angle = float(np.arccos(cos))
    if angle < 1e-9:
        return np.zeros(3)
    if angle > np.pi - 1e-6:
        return np.asarray(Rotation.from_matrix(R).as_rotvec(), dtype=float)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return axis * (angle / (2.0 * np.sin(angle)))


def _exp(w):
    angle = float(np.sqrt(w @ w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _on_line(T_a, T_b, w, angle, u):
    T = T_a.copy()
    if angle > 0.0:
        T[:3, :3] = T_a[:3, :3] @ _exp(u * w)
    T[:3, 3] = (1.0 - u) * T_a[:3, 3] + u * T_b[:3, 3]
    return T


def _python_walk(kin, arm, poses, q_start, step_m, extra):
    """The walk as ``follow`` did it in Python: (qs or None, reached, reason)."""
    branch = branch_of(kin.model, q_start)
    qs, reached = [np.asarray(q_start, dtype=float)], [poses[0]]
    radius = max(extra, 0.2)
    h = 0.5 * step_m
    h_min = h / 2**_MAX_HALVINGS
    for T_a, T_b in zip(poses[:-1], poses[1:], strict=True):
        dist = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
        w = _log(T_a[:3, :3].T @ T_b[:3, :3])
        angle = float(np.linalg.norm(w))
        length = max(dist, angle * radius)
        u = 0.0
        while u < 1.0:
            if length <= 0.0 or u + h / length >= 1.0 - 1e-9:
                u_next, T = 1.0, T_b
            else:
                u_next = u + h / length
                T = _on_line(T_a, T_b, w, angle, u_next)
            q_prev = qs[-1]
            q = kin.ik_on_branch(T, branch, q_prev)
            if q is None:
                return None, reached, f"no IK at ({T[0, 3]:.3f}, {T[1, 3]:.3f}, {T[2, 3]:.3f})"
            jump = float(np.max(np.abs(q - q_prev)))
            moved = arm.max_displacement(q_prev, q, extra)
            taken = (u_next - u) * length
            fit = taken * min(
                0.8 * step_m / max(moved, 1e-12), 0.8 * _MAX_JOINT_STEP_RAD / max(jump, 1e-12)
            )
            if moved <= step_m and jump <= _MAX_JOINT_STEP_RAD:
                qs.append(q)
                reached.append(T)
                u = u_next
                h = max(h_min, min(2.0 * h, fit)) if taken > 0.0 else h
                continue
            if taken <= h_min:
                joint = int(np.argmax(np.abs(q - q_prev))) + 1
                return None, reached, f"joint {joint} jumps {jump:.2f} rad"
            h = max(0.5 * h_min, min(0.5 * taken, fit))
    return np.array(qs), reached, ""


def _random_path(rng, kin):
    """A start configuration and 2 to 4 tool poses from its TCP on."""
    lo, hi = kin.model.lower_rad, kin.model.upper_rad
    q0 = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
    if rng.random() < 0.2:  # near the wrist's singularity, where the closed form may miss
        q0[4] = rng.choice([-1.0, 0.0, 1.0]) * 10 ** rng.uniform(-12, -4)
    poses = [kin.tcp(q0)]
    for _ in range(rng.integers(1, 4)):
        T = poses[-1].copy()
        T[:3, 3] += rng.normal(scale=rng.choice([0.0, 0.05, 0.3]), size=3)
        turn = rng.normal(size=3) * rng.choice([0.0, 0.3, 1.5])
        if rng.random() < 0.1:  # a half turn: the rotation vector from scipy
            turn = np.pi * turn / max(np.linalg.norm(turn), 1e-9)
        T[:3, :3] = T[:3, :3] @ Rotation.from_rotvec(turn).as_matrix()
        poses.append(T)
    return q0, np.array(poses)


def _short_reason(reason):
    """The part of ``follow``'s reason the Python walk above states."""
    if reason.startswith("no IK"):
        return "no IK at " + reason.split("position ")[1].removesuffix(" m")
    return reason.split(" between")[0]


def test_the_compiled_walk_keeps_the_python_walks_configurations(monkeypatch):
    solves = Counter()
    python_ik = ArmKinematics.ik_on_branch

    def counted(self, T, branch, q_ref):
        solves[self.model.name] += 1
        return python_ik(self, T, branch, q_ref)

    wc = default_workcell()
    outcomes = Counter()
    for arm_name, seed in (("A", 26), ("B", 62)):
        kin, arm = wc.kinematics(arm_name), wc.collision_model(arm_name)
        rng = np.random.default_rng(seed)
        for _ in range(100):
            q0, poses = _random_path(rng, kin)
            step_m = float(rng.choice([0.002, 0.005, 0.01]))
            extra = float(rng.choice([0.0, 0.1, 0.6]))
            qs, reached, reason = _python_walk(kin, arm, poses, q0, step_m, extra)
            with monkeypatch.context() as m:
                m.setattr(ArmKinematics, "ik_on_branch", counted)
                res = follow(kin, arm, poses, q0, step_m=step_m, extra_radius_m=extra)
            assert (res.q is None) == (qs is None)
            if qs is not None:
                assert res.q.tobytes() == qs.tobytes()
            assert res.poses.tobytes() == np.array(reached).tobytes()
            assert _short_reason(res.reason) == reason
            outcomes[reason.split(" ")[0] if reason else "followed"] += 1
    # Paths followed, both ways of failing, and poses only the slower IK solves.
    assert outcomes["followed"] > 10 and outcomes["no"] > 10 and outcomes["joint"] > 2, outcomes
    assert sum(solves.values()) > outcomes["no"], (solves, outcomes)
