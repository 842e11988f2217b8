"""``check_two_arm_plan``: an independent check of a two-arm ``Plan``.

Written apart from the planner on purpose: it uses neither ``furniplan.assembly``
nor ``furniplan.robot`` (collision, kinematics) — its arm model is its own
(``arm_model``: a DH chain cross-checked at every sample against
``ur_analytic_ik``'s flange pose, coal capsules per link stretch, the cup a
cylinder flat at its face), slimmer than the planner's so a touch of the
planner's margin is not reported. It replays each arm's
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
from typing import Any

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import HOME_Q, LIMIT_RAD, SPEED_RAD_S, Arm, Jaws
from furniplan.check.grips import Grip, grip_widths, grips_of, width_at, widths_along
from furniplan.check.holds import check_holds
from furniplan.check.replay import PartTrack, kind_along, q_along, replay_collisions
from furniplan.check.sequence import check_disassembly
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan, Segment


@dataclass(frozen=True)
class CheckResult:
    """What the checker found: ``problems`` empty means the plan passed."""

    problems: tuple[str, ...]
    samples: int

    @property
    def ok(self) -> bool:
        return not self.problems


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
    if dp is None:
        return CheckResult(("the plan has no assembly sequence to check",), 0)
    problems += [f"sequence: {p}" for p in check_disassembly(assembly, dp)]
    cup_r = max(0.5 * cup_diameter_m - 0.002, 0.005)
    arms = {}
    for n, T in plan.T_world_base.items():
        rec: dict[str, Any] = dict(plan.tools.get(n, {}))
        jaws = Jaws.of(rec)
        length = float(rec.get("length_m", tool_length_m)) if rec else tool_length_m
        r = cup_r if not rec or jaws else max(0.5 * float(rec["cup_diameter_m"]) - 0.002, 0.005)
        arms[n] = Arm(n, np.asarray(T, dtype=float), length, r, jaws=jaws)
    segs = {n: list(plan.segments(n)) for n in arms}
    problems += joint_problems(segs)
    # The plan's frame, applied here from the plan's own record: the assembly moved by
    # T_world_assembly; each part's frame is its mesh's (body) frame.
    T_plan = np.asarray(dp.T_world_assembly, dtype=float)
    bvhs = {p.name: _bvh(p.mesh) for p in assembly.parts}
    final = {p.name: T_plan @ p.T_world_part for p in assembly.parts}
    staged = {s.part: s.T_world_staged for s in plan.steps}
    grasp = {s.part: s.grasp.T_part_tcp for s in plan.steps}
    grips = grips_of(plan)
    if isinstance(grips, str):
        return CheckResult((grips,), 0)
    by_part: dict[str, list[Grip]] = {}
    for g in grips:
        by_part.setdefault(g.part, []).append(g)
    widths = grip_widths(plan, grips)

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
            x = (arms[s.arm].tcp(q) @ inv)[:3, 3]
            p0, p1 = path[:-1], path[1:]
            d = p1 - p0
            u = np.clip(((x - p0) * d).sum(1) / np.maximum((d * d).sum(1), 1e-18), 0, 1)
            gap = np.linalg.norm(p0 + u[:, None] * d - x, axis=1).min()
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
        shapes = {n: a.shapes(frames[n], widths_along(widths, n, t, a), collision_m)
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
            for nm, box, tf in a.tool_boxes(q, width_at(widths, g.arm, t, a)):
                if not nm.startswith("pad"):
                    continue
                d = coal.distance(box, tf, bvhs[g.part], ptf, dreq, coal.DistanceResult())
                if d > 1e-3:
                    out.append(
                        f"arm {g.arm} {nm} {d * 1e3:.1f} mm off part {g.part!r} at {t:.2f} s"
                    )
    return out


def joint_problems(segs: dict[str, list[Segment]], slack: float = 1e-3) -> list[str]:
    """Each arm's waypoints within its joint limits, and its joint speeds between
    consecutive waypoints within the UR5's (``slack``: relative round-off allowed);
    the first fault of each kind per arm and joint."""
    out: list[str] = []
    for arm, ss in segs.items():
        seen: set[tuple[str, int]] = set()
        for s in ss:
            over = np.abs(s.q) > LIMIT_RAD * (1.0 + slack)
            for k, j in zip(*np.nonzero(over), strict=True):
                if ("limit", int(j)) not in seen:
                    seen.add(("limit", int(j)))
                    out.append(
                        f"arm {arm} joint {j + 1} at {s.q[k, j]:.3f} rad, past its limit "
                        f"±{LIMIT_RAD[j]:.3f}, at {s.times[k]:.2f} s ({s.kind})"
                    )
            dt = np.diff(s.times)
            if len(dt) and dt.min() <= 0.0:
                out.append(f"arm {arm}: {s.kind} segment's times do not increase")
                continue
            speed = np.abs(np.diff(s.q, axis=0)) / dt[:, None]
            fast = speed > SPEED_RAD_S * (1.0 + slack)
            for k, j in zip(*np.nonzero(fast), strict=True):
                if ("speed", int(j)) not in seen:
                    seen.add(("speed", int(j)))
                    out.append(
                        f"arm {arm} joint {j + 1} moves at {speed[k, j]:.2f} rad/s, past its "
                        f"{SPEED_RAD_S[j]:.2f}, at {s.times[k]:.2f} s ({s.kind})"
                    )
    return out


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
