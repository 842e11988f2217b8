"""``check_two_arm_plan``: an independent check of a two-arm ``Plan``.

Written apart from the planner on purpose: it uses neither ``furniplan.assembly``
nor ``furniplan.robot`` (collision, kinematics) — its forward kinematics is its
own DH chain, cross-checked at every sample against ``ur_analytic_ik``'s
flange pose, and its arm shapes are its own coal capsules (one per link
stretch; the cup a cylinder, flat at its face), slimmer than the planner's so
a touch of the planner's margin is not reported. It replays each arm's
segments at fine resolution (no point of an arm moves more than ``step_m``
between two samples) and checks:

- joint limits, and joint speeds between timed samples;
- no arm–arm, arm–part, arm–floor or self collision (part meshes as coal BVHs;
  the cup, or the jaws' pads, may touch the part it holds or is about to grip
  or has released); parallel jaws are the plan's recorded tool as boxes (palm,
  finger links, pads), closed on the part's recorded width while gripping and
  open around it otherwise, and each pad touches the part it grips;
- while suction is on, the part moves rigidly with the tool; suction starts at
  the part's staged pose; each part ends at its final pose;
- during ``insert`` the part's motion equals its finishing path;
- after the first step, another arm grips a placed part all through each insertion,
  or the step says why it needs no holder (``holds.py``);
- the plan's sequence passes the disassembly checker (``check_disassembly``).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import ur_analytic_ik
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan, Segment

from .arm_replay import PartTrack, box_shape, capsule_shape, kind_along, q_along, replay_collisions
from .disassembly import check_disassembly
from .holds import check_holds

# UR5 and UR10e DH parameters and limits (Universal Robots' published table), the
# checker's own copy.
_DH = {
    "ur5": ((0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823), (0.0, -0.425, -0.39225, 0, 0, 0)),
    "ur10e": (
        (0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655),
        (0.0, -0.6127, -0.57155, 0, 0, 0),
    ),
}
# Per model, the link stretches' offsets along the joint axes (upper arm, forearm) and
# the radii of the upper arm, forearm and wrist capsules: inside the arm's real tubes
# (from UR's drawings), so a miss here is a miss of the arm.
_LINKS = {
    "ur5": (0.136, 0.016, 0.045, 0.038, 0.038),
    "ur10e": (0.176, 0.039, 0.055, 0.046, 0.040),
}
_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
_SPEED = np.full(6, np.pi)
_LIMIT = np.array([2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi])
HOME_Q = np.array([0.0, -np.pi / 2, np.pi / 4, -np.pi / 4, -np.pi / 2, 0.0])


@dataclass(frozen=True)
class CheckResult:
    """What the checker found: ``problems`` empty means the plan passed."""

    problems: tuple[str, ...]
    samples: int

    @property
    def ok(self) -> bool:
        return not self.problems


def _fk(q: NDArray[np.float64], d: tuple, a: tuple) -> NDArray[np.float64]:
    """(7, 4, 4) DH frames 0..6 in the base frame."""
    out = np.empty((7, 4, 4))
    out[0] = np.eye(4)
    for k in range(6):
        c, s = np.cos(q[k]), np.sin(q[k])
        ca, sa = np.cos(_ALPHA[k]), np.sin(_ALPHA[k])
        A = np.array(
            [
                [c, -s * ca, s * sa, a[k] * c],
                [s, c * ca, -c * sa, a[k] * s],
                [0.0, sa, ca, d[k]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        out[k + 1] = out[k] @ A
    return out


@dataclass(frozen=True)
class _Jaws:
    """A parallel gripper as the plan records it (metres, flange frame)."""

    stroke: float
    pad_w: float
    pad_len: float
    finger_t: float
    palm: tuple[float, float]
    palm_depth: float
    margin: float

    @staticmethod
    def of(d: dict) -> _Jaws | None:
        if d.get("kind") != "parallel":
            return None
        return _Jaws(float(d["stroke_m"]), float(d["pad_width_m"]), float(d["pad_length_m"]),
                     float(d["finger_thickness_m"]), tuple(d["palm_m"]), float(d["palm_depth_m"]),
                     float(d.get("open_margin_m", 0.005)))  # fmt: skip

    def boxes(self, length: float, width: float) -> list[tuple[str, NDArray, NDArray]]:
        """(name, centre, half extents) in the flange frame, pads ``width`` apart.
        The finger links stand 3 mm back from the pads' faces."""
        px, py = 0.5 * self.palm[0], 0.5 * self.palm[1]
        out = [
            (
                "palm",
                np.array([0, 0, 0.5 * self.palm_depth]),
                np.array([px, py, 0.5 * self.palm_depth]),
            )
        ]
        tip, top = length + 0.5 * self.pad_len, length - 0.5 * self.pad_len
        for side, s in (("l", -1.0), ("r", 1.0)):
            for nm, inner, z0, z1 in (("finger", 0.5 * width + 0.003, self.palm_depth, top),
                                      ("pad", 0.5 * width, top, tip)):  # fmt: skip
                outer = 0.5 * width + self.finger_t
                c = np.array([s * 0.5 * (inner + outer), 0.0, 0.5 * (z0 + z1)])
                out.append((f"{nm}_{side}", c, np.array([0.5 * (outer - inner), 0.5 * self.pad_w,
                                                           0.5 * (z1 - z0)])))  # fmt: skip
        return out


@dataclass(frozen=True)
class _Arm:
    """An arm for the checker: base pose, tool length and capsules (and jaws)."""

    name: str
    T_world_base: NDArray[np.float64]
    tool_length_m: float
    cup_radius_m: float
    model: str = "ur5"
    jaws: _Jaws | None = None

    def frames(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        d, a = _DH[self.model]
        F = _fk(q, d, a)
        ref = np.asarray(getattr(ur_analytic_ik, self.model).forward_kinematics(*q), dtype=float)
        if np.abs(ref - F[6]).max() > 1e-6:
            raise AssertionError("checker FK disagrees with ur_analytic_ik")
        return self.T_world_base @ F

    def frames_many(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, 7, 4, 4) world DH frames 0..6 at configurations q (n, 6), each flange pose
        checked against ``ur_analytic_ik``."""
        d, a = _DH[self.model]
        F = np.tile(np.eye(4), (len(q), 7, 1, 1))
        for k in range(6):
            c, s = np.cos(q[:, k]), np.sin(q[:, k])
            ca, sa = np.cos(_ALPHA[k]), np.sin(_ALPHA[k])
            A = np.zeros((len(q), 4, 4))
            A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = c, -s * ca, s * sa, a[k] * c
            A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = s, c * ca, -c * sa, a[k] * s
            A[:, 2, 1], A[:, 2, 2], A[:, 2, 3], A[:, 3, 3] = sa, ca, d[k], 1.0
            F[:, k + 1] = F[:, k] @ A
        fk = getattr(ur_analytic_ik, self.model).forward_kinematics
        ref = np.array([fk(*qi) for qi in q]).reshape(-1, 4, 4)
        if len(q) and np.abs(ref - F[:, 6]).max() > 1e-6:
            raise AssertionError("checker FK disagrees with ur_analytic_ik")
        return self.T_world_base @ F

    @property
    def T_flange_tcp(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[2, 3] = self.tool_length_m
        return T

    def shapes(self, F: NDArray[np.float64], width: NDArray[np.float64], margin_m: float):
        """The arm's shapes over frames F (n, 7, 4, 4): a capsule per link stretch, then
        the cup, or the jaws' boxes with their pads ``width`` (n,) apart."""
        o, z = F[:, :, :3, 3], F[:, :, :3, 2]
        up, fore, r_up, r_fore, r_wr = _LINKS[self.model]
        stretches = [
            ("upper_arm", o[:, 1] + up * z[:, 1], o[:, 2] + up * z[:, 2], r_up),
            ("forearm", o[:, 2] + fore * z[:, 2], o[:, 3] + fore * z[:, 3], r_fore),
            # Along the wrist 1 and wrist 2 axes, inside the planner's housings (a
            # single o3 -> o5 capsule would cut across the corner, outside them).
            ("wrist", o[:, 3] + 0.012 * z[:, 3], o[:, 4], r_wr),
            ("wrist2", o[:, 4], o[:, 5], r_wr),
        ]
        if self.jaws is None:
            cup_top = o[:, 6] + (self.tool_length_m - 0.02) * z[:, 6]
            tcp = o[:, 6] + self.tool_length_m * z[:, 6]
            stretches += [
                ("tool", o[:, 6], cup_top, 0.016),
                ("cup", cup_top, tcp, self.cup_radius_m),
            ]
        out = [capsule_shape(nm, p0, p1, r, margin_m, flat=nm == "cup")
               for nm, p0, p1, r in stretches]  # fmt: skip
        if self.jaws is None:
            return out
        boxes = self.jaws.boxes(self.tool_length_m, 0.0)
        centre = np.zeros((len(boxes), len(width), 3))
        for w in np.unique(width):
            at = width == w
            for k, (_, c, _) in enumerate(self.jaws.boxes(self.tool_length_m, float(w))):
                centre[k, at] = c
        return out + [box_shape(nm, h, F[:, 6], centre[k], margin_m)
                      for k, (nm, _, h) in enumerate(boxes)]  # fmt: skip

    def tool_boxes(
        self, q: NDArray[np.float64], width: float
    ) -> list[tuple[str, coal.Box, coal.Transform3s]]:
        """The jaws' boxes in the world, pads ``width`` apart (none for a cup)."""
        if self.jaws is None:
            return []
        F = self.frames(q)[6]
        out = []
        for nm, c, h in self.jaws.boxes(self.tool_length_m, width):
            out.append(
                (
                    nm,
                    coal.Box(*(2 * h)),
                    coal.Transform3s(F[:3, :3].copy(), F[:3, :3] @ c + F[:3, 3]),
                )
            )
        return out

    def tcp(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        F = self.frames(q)[6]
        T = np.eye(4)
        T[2, 3] = self.tool_length_m
        return F @ T


def _bvh(mesh) -> coal.BVHModelOBBRSS:
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(mesh.faces), len(mesh.vertices))
    m.addVertices(np.ascontiguousarray(mesh.vertices, dtype=np.float64))
    m.addTriangles(np.ascontiguousarray(mesh.faces, dtype=np.int64))
    m.endModel()
    return m


def _q_at(segs: list[Segment], t: float, home: NDArray[np.float64]) -> NDArray[np.float64]:
    """Configuration of one arm at time t: interpolated in its segment, else the last one."""
    q = home
    for s in segs:
        if s.start_s <= t <= s.end_s:
            return np.array([np.interp(t, s.times, s.q[:, j]) for j in range(6)])
        if s.end_s < t:
            q = s.q[-1]
    return q


def check_two_arm_plan(
    plan: Plan,
    assembly: Assembly,
    *,
    tool_length_m: float = 0.12,
    cup_diameter_m: float = 0.03,
    step_m: float = 0.005,
    collision_m: float = 1.0e-3,
    pose_tol_m: float = 1.0e-4,
) -> CheckResult:
    """Check ``plan`` for ``assembly`` as loaded from its blueprint (the checker turns
    it into the plan's frame by the plan's recorded ``T_world_assembly``)."""
    problems: list[str] = []
    if plan.status != "planned":
        return CheckResult((f"plan status is {plan.status!r}",), 0)
    dp = plan.disassembly
    assert dp is not None
    problems += [f"sequence: {p}" for p in check_disassembly(assembly, dp)]
    cup_r = max(0.5 * cup_diameter_m - 0.002, 0.005)
    arms = {}
    for n, T in plan.T_world_base.items():
        rec = plan.tools.get(n, {})
        jaws = _Jaws.of(rec)
        length = float(rec.get("length_m", tool_length_m)) if rec else tool_length_m
        r = cup_r if not rec or jaws else max(0.5 * float(rec["cup_diameter_m"]) - 0.002, 0.005)
        model = plan.model_of(n)
        if model not in _DH:
            return CheckResult((f"arm {n}: the checker knows no {model!r} arm",), 0)
        arms[n] = _Arm(n, np.asarray(T, dtype=float), length, r, model=model, jaws=jaws)
    segs = {n: list(plan.segments(n)) for n in arms}
    # The plan's frame, applied here from the plan's own record: the assembly moved by
    # T_world_assembly; each part's frame is its mesh's (body) frame.
    T_plan = np.asarray(dp.T_world_assembly, dtype=float)
    bvhs = {p.name: _bvh(p.mesh) for p in assembly.parts}
    final = {p.name: T_plan @ p.T_world_part for p in assembly.parts}
    staged = {s.part: s.T_world_staged for s in plan.steps}
    grasp = {s.part: s.grasp.T_part_tcp for s in plan.steps}
    grips = _grips(plan)
    if isinstance(grips, str):
        return CheckResult((grips,), 0)
    by_part: dict[str, list[_Grip]] = {}
    for g in grips:
        by_part.setdefault(g.part, []).append(g)
    widths = _grip_widths(plan, grips)

    def tcp_at(arm: str, t: float) -> NDArray[np.float64]:
        return arms[arm].tcp(_q_at(segs[arm], t, HOME_Q))

    # The first grip of a part picks it at its staged pose with its step's grasp and lets
    # go at its final pose; later grips (a holding arm regrasping) hold it there.
    part_grasp: dict[tuple[str, float], NDArray[np.float64]] = {}
    for p, gs in by_part.items():
        for k, g in enumerate(gs):
            T_on = tcp_at(g.arm, g.t_on)
            if k == 0:
                if p not in staged:
                    problems.append(f"part {p!r}: gripped but placed by no step")
                    continue
                if np.abs(T_on - staged[p] @ grasp[p]).max() > 1e-3:
                    problems.append(f"part {p!r}: arm {g.arm} grips it away from its staged pose")
                part_grasp[(p, g.t_on)] = grasp[p]
            else:
                part_grasp[(p, g.t_on)] = np.linalg.inv(final[p]) @ T_on
            if not np.isfinite(g.t_off):
                problems.append(f"part {p!r}: suction never turned off")
                continue
            T = tcp_at(g.arm, g.t_off) @ np.linalg.inv(part_grasp[(p, g.t_on)])
            err = float(np.linalg.norm(T[:3, 3] - final[p][:3, 3]))
            if err > pose_tol_m or np.abs(T[:3, :3] - final[p][:3, :3]).max() > 1e-3:
                problems.append(f"part {p!r} released {err * 1e3:.2f} mm from its final pose")

    # The part poses at time t: staged, carried (tcp @ inv(grasp)), or home.
    def part_pose(name: str, t: float) -> tuple[NDArray[np.float64], str | None]:
        gs = by_part.get(name, [])
        if not gs:
            return staged.get(name, final[name]), None
        if t < gs[0].t_on:
            return staged[name], None
        for g in gs:
            if g.t_on <= t <= g.t_off:
                T_grasp = part_grasp.get((name, g.t_on))
                if T_grasp is None:
                    return final[name], g.arm
                return tcp_at(g.arm, t) @ np.linalg.inv(T_grasp), g.arm
        return final[name], None

    # Insert motions follow the finishing path.
    for s in (s for ss in segs.values() for s in ss if s.kind == "insert"):
        assert s.part is not None
        path = dp.finishing_path(s.part)[:, :3, 3]
        inv = np.linalg.inv(grasp[s.part])
        for q in s.q:
            p = (arms[s.arm].tcp(q) @ inv)[:3, 3]
            a, b = path[:-1], path[1:]
            d = b - a
            u = np.clip(((p - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-18), 0, 1)
            gap = np.linalg.norm(a + u[:, None] * d - p, axis=1).min()
            if gap > pose_tol_m:
                problems.append(
                    f"part {s.part!r}: insert leaves its finishing path by {gap * 1e3:.2f} mm"
                )
                break

    # Collisions, replayed at fine resolution over the whole plan.
    times = _sample_times(plan, arms, segs, step_m)
    radius = {p.name: float(np.linalg.norm(p.mesh.vertices, axis=1).max()) for p in assembly.parts}
    reported: set[str] = set()

    def scene_of(t: NDArray[np.float64]) -> tuple[dict, dict]:
        frames = {n: a.frames_many(q_along(segs[n], t, HOME_Q)) for n, a in arms.items()}
        shapes = {n: a.shapes(frames[n], _widths_along(widths, n, t, a), collision_m)
                  for n, a in arms.items()}  # fmt: skip
        tcp = {n: frames[n][:, 6] @ arms[n].T_flange_tcp for n in arms}
        tracks = {p.name: _track(p.name, t, tcp, by_part, staged, final, part_grasp)
                  for p in assembly.parts}  # fmt: skip
        return shapes, tracks

    def touching(part: str, arm: str, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        near = np.zeros(len(t), dtype=bool)
        for g in by_part.get(part, []):
            if g.arm == arm:
                before = (g.t_on - 3.0 <= t) & (t <= g.t_on)
                near |= before | ((g.t_off <= t) & (t <= g.t_off + 3.0))
        return near

    def carrying(arm: str, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.isin(kind_along(segs[arm], t), ("lift", "carry"))

    replay_collisions(times, scene_of, touching, carrying, bvhs, radius, collision_m,
                      lambda what, t: _report(problems, reported, what, t))  # fmt: skip
    problems += _pads_on_parts(arms, segs, grips, widths, part_pose, bvhs)
    problems += check_holds(plan, grips)
    return CheckResult(tuple(problems), len(times))


def _grip_widths(plan: Plan, grips: list[_Grip]) -> dict[str, list[tuple[float, float, float]]]:
    """Arm → (t_on, t_off, part width) of its grips, the width from the grasp recorded:
    the placing step's grasp for its own arm, else the width its "hold" event records
    (a regrasp by the other arm)."""
    placing = {(s.arm, s.part): s.grasp.width_m for s in plan.steps}
    out: dict[str, list[tuple[float, float, float]]] = {}
    for g in grips:
        held = [
            e.width_m
            for e in plan.events
            if e.kind == "hold" and (e.arm, e.part) == (g.arm, g.part) and e.width_m > 0
            and g.t_on <= e.time_s <= g.t_off
        ]  # fmt: skip
        w = held[0] if held else placing.get((g.arm, g.part), 0.0)
        out.setdefault(g.arm, []).append((g.t_on, g.t_off, w))
    return out


def _width_at(widths: dict, arm: str, t: float, a: _Arm) -> float:
    """Pads apart at time t: on the part while gripping, else open round the part of the
    grip before (or, before any, the first one)."""
    if a.jaws is None:
        return 0.0
    grips = widths.get(arm, [])
    last = None
    for t_on, t_off, w in grips:
        if t_on <= t <= t_off:
            return w
        if t_on <= t:
            last = w
    if last is None:
        last = grips[0][2] if grips else a.jaws.stroke - 2 * a.jaws.margin
    return min(last + 2 * a.jaws.margin, a.jaws.stroke)


def _widths_along(widths: dict, arm: str, t: NDArray[np.float64], a: _Arm) -> NDArray[np.float64]:
    """(n,) ``_width_at`` at each time."""
    return np.array([_width_at(widths, arm, float(ti), a) for ti in t])


def _track(name, t, tcp, by_part, staged, final, part_grasp) -> PartTrack:
    """A part's poses at times t: staged before its first grip, carried (tcp @
    inv(grasp)) while gripped, else at its final pose."""
    gs = by_part.get(name, [])
    T = np.tile(final[name] if gs else staged.get(name, final[name]), (len(t), 1, 1))
    holder = np.full(len(t), None, dtype=object)
    if gs:
        T[t < gs[0].t_on] = staged[name]
    for g in reversed(gs):  # the first grip holding t wins
        inside = (g.t_on <= t) & (t <= g.t_off)
        T_grasp = part_grasp.get((name, g.t_on))
        T[inside] = final[name] if T_grasp is None else tcp[g.arm][inside] @ np.linalg.inv(T_grasp)
        holder[inside] = g.arm
    return PartTrack(T, holder)


def _pads_on_parts(arms, segs, grips, widths, part_pose, bvhs) -> list[str]:
    """Each pad touches the part it grips (within 1 mm) when the jaws close and open."""
    out = []
    dreq = coal.DistanceRequest()
    for g in grips:
        a = arms[g.arm]
        if a.jaws is None:
            continue
        for t in (g.t_on, g.t_off) if np.isfinite(g.t_off) else (g.t_on,):
            T, _ = part_pose(g.part, t)
            ptf = coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
            q = _q_at(segs[g.arm], t, HOME_Q)
            for nm, box, tf in a.tool_boxes(q, _width_at(widths, g.arm, t, a)):
                if not nm.startswith("pad"):
                    continue
                d = coal.distance(box, tf, bvhs[g.part], ptf, dreq, coal.DistanceResult())
                if d > 1e-3:
                    out.append(
                        f"arm {g.arm} {nm} {d * 1e3:.1f} mm off part {g.part!r} at {t:.2f} s"
                    )
    return out


@dataclass(frozen=True)
class _Grip:
    """One suction interval: ``arm`` holds ``part`` from t_on to t_off (inf: never off)."""

    part: str
    arm: str
    t_on: float
    t_off: float


def _grips(plan: Plan) -> list[_Grip] | str:
    """Suction intervals from the events, in time order; a message when they are not
    well formed (an arm gripping two parts, an off without an on)."""
    holding: dict[str, tuple[str, float]] = {}
    out: list[_Grip] = []
    for e in sorted(plan.events, key=lambda e: e.time_s):
        if e.kind == "suction_on":
            if e.arm in holding:
                return f"arm {e.arm} grips {e.part!r} at {e.time_s:.2f} s while holding another"
            holding[e.arm] = (e.part, e.time_s)
        elif e.kind == "suction_off":
            held = holding.pop(e.arm, None)
            if held is None or held[0] != e.part:
                return f"arm {e.arm} releases {e.part!r} at {e.time_s:.2f} s without holding it"
            out.append(_Grip(e.part, e.arm, held[1], e.time_s))
    out += [_Grip(p, a, t, np.inf) for a, (p, t) in holding.items()]
    return sorted(out, key=lambda g: g.t_on)


def _report(problems: list[str], reported: set[str], what: str, t: float) -> None:
    if what not in reported:
        reported.add(what)
        problems.append(f"{what} at {t:.2f} s")


def _sample_times(plan: Plan, arms: dict, segs: dict, step_m: float) -> NDArray[np.float64]:
    """Times such that no arm point moves more than step_m between two (bound: joint
    step times 1.2 m, more than any UR5 point's distance from a joint axis plus a part)."""
    out = [np.array([0.0, plan.duration_s])]
    for ss in segs.values():
        for s in ss:
            for k in range(len(s.times) - 1):
                dq = float(np.abs(s.q[k + 1] - s.q[k]).sum())
                n = max(1, int(np.ceil(dq * 1.2 / step_m)))
                out.append(np.linspace(s.times[k], s.times[k + 1], n + 1))
    return np.unique(np.concatenate(out))
