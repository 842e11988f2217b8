"""``check_two_arm_plan``: an independent check of a two-arm ``Plan``.

Written apart from the planner on purpose: it uses neither ``furniplan.two_arm``
nor ``furniplan.robot`` (collision, kinematics) — its arm model is its own
(``arm_model``: a DH chain cross-checked at every sample against
``ur_analytic_ik``'s flange pose, coal capsules per link stretch, the cup a
cylinder flat at its face), slimmer than the planner's so a touch of the
planner's margin is not reported. It replays each arm's
segments at fine resolution (no point of an arm moves more than ``step_m``
between two samples) and checks:

- joint limits, and joint speeds between timed samples;
- no arm–arm, arm–part, arm–floor or self collision (part meshes as coal BVHs,
  and the walls of the staging racks the plan records and the boxes of its cell,
  a tool changer's stand among them, which stand still;
  the cup, or the jaws' pads, may touch the part it holds or is about to grip
  or has released); parallel jaws are the plan's recorded tool as boxes (palm,
  finger links, pads), closed on the part's recorded width while gripping and
  open around it otherwise, and each pad touches the part it grips;
- while suction is on, the part moves rigidly with the tool; suction starts at
  the part's staged pose, clear of every rack's wall; each part ends at its final
  pose;
- during ``insert`` the part's motion equals its finishing path;
- after the first step, another arm grips a placed part all through each insertion,
  or the step says why it needs no holder (``holds.py``);
- the plan's sequence passes the disassembly checker (``check_disassembly``);
- each arm with the tool it carries at each time, and every tool change at the
  arm's dock, still, gripping nothing, as the plan's cell allows (``tool_changes.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.check.arm_model import HOME_Q, KNOWN_MODELS, Arm, Jaws
from furniplan.check.cups import cup_problems
from furniplan.check.grips import Grip, grip_widths, grips_of, width_at, widths_along
from furniplan.check.holds import check_holds
from furniplan.check.joints import cell_speeds, joint_problems
from furniplan.check.racks import cell_obstacles, rack_walls, staged_wall_problems
from furniplan.check.replay import (
    CollisionScene,
    PartTrack,
    kind_along,
    q_along,
    replay_collisions,
)
from furniplan.check.sequence import check_disassembly
from furniplan.check.tool_changes import ToolArms, change_problems, window_times
from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh
from furniplan.plan import Plan, Segment


class DisassemblyRecord(Protocol):
    """What the arm check reads of the plan's sequence (a ``DisassemblyPlan``)."""

    @property
    def T_world_assembly(self) -> NDArray[np.float64]: ...
    def finishing_path(self, part: str) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class CheckResult:
    """What the checker found: ``problems`` empty means the plan passed."""

    problems: tuple[str, ...]
    samples: int

    @property
    def ok(self) -> bool:
        return not self.problems


def _q_at(segs: list[Segment], t: float, home: NDArray[np.float64]) -> NDArray[np.float64]:
    """Configuration of one arm at time t: interpolated in its segment, else the last one."""
    q = home
    for s in segs:
        if s.start_s <= t <= s.end_s:
            return np.array([np.interp(t, s.times, s.q[:, j]) for j in range(6)])
        if s.end_s < t:
            q = s.q[-1]
    return q


@dataclass(frozen=True)
class CheckTolerances:
    """How finely and how strictly the plan is checked.

    step_m: the most an arm point moves between two samples; collision_m: the
    penetration tolerated; pose_tol_m: how far a part may be released from its
    final pose, or leave its finishing path.
    """

    step_m: float = 0.005
    collision_m: float = 1.0e-3
    pose_tol_m: float = 1.0e-4


def check_two_arm_plan(
    plan: Plan,
    assembly: Assembly,
    *,
    tool_length_m: float = TOOL_LENGTH_M,
    cup_diameter_m: float = CUP_DIAMETER_M,
    tolerances: CheckTolerances = CheckTolerances(),
) -> CheckResult:
    """Check ``plan`` for ``assembly`` as loaded from its blueprint (the checker turns
    it into the plan's frame by the plan's recorded ``T_world_assembly``).

    tool_length_m, cup_diameter_m: the suction tool of arms the plan records no tool
    for; tolerances: the sampling step and what the checks let pass.
    """
    if plan.status != "planned":
        return CheckResult((f"plan status is {plan.status!r}",), 0)
    if plan.disassembly is None:
        return CheckResult(("the plan has no assembly sequence to check",), 0)
    unknown = [f"arm {n}: the checker knows no {plan.model_of(n)!r} arm"
               for n in plan.T_world_base if plan.model_of(n) not in KNOWN_MODELS]  # fmt: skip
    if unknown:
        return CheckResult(tuple(unknown), 0)
    problems = [f"sequence: {p}" for p in check_disassembly(assembly, plan.disassembly)]
    arms = ToolArms(plan, tool_arms_of(plan, tool_length_m, cup_diameter_m))
    problems += joint_problems({n: list(plan.segments(n)) for n in arms.arms}, cell_speeds(plan))
    grips = grips_of(plan)
    if isinstance(grips, str):
        return CheckResult((*problems, grips), 0)
    scene = _Scene(plan, plan.disassembly, assembly, arms, grips)
    problems += change_problems(plan, arms, scene.segs, grips)
    problems += scene.grip_problems(tolerances.pose_tol_m)
    problems += scene.insert_problems(tolerances.pose_tol_m)
    found, samples = scene.collision_problems(tolerances.step_m, tolerances.collision_m)
    problems += found
    problems += staged_wall_problems(plan, scene.walls, scene.bvhs, tolerances.collision_m)
    problems += scene.pad_problems()
    problems += check_holds(plan, grips)
    problems += cup_problems(plan, assembly, arms.at)
    return CheckResult(tuple(problems), samples)


def arms_of(plan: Plan, tool_length_m: float, cup_diameter_m: float) -> dict[str, Arm]:
    """Each arm of the plan with its recorded tool at the start (the suction tool given,
    where the plan records none); the cup 2 mm slimmer than its radius, at least 5 mm."""
    return {
        n: _arm(plan, n, dict(plan.tools.get(n, {})), tool_length_m, cup_diameter_m)
        for n in plan.T_world_base
    }


def tool_arms_of(
    plan: Plan, tool_length_m: float, cup_diameter_m: float
) -> dict[str, dict[str, Arm]]:
    """Each arm of the plan with each tool it carries (spec → arm; ``arms_of``'s one
    tool, under "", in a plan without tool changes)."""
    out: dict[str, dict[str, Arm]] = {}
    for n in plan.T_world_base:
        records = plan.tool_records(n) or {"": {}}
        out[n] = {s: _arm(plan, n, r, tool_length_m, cup_diameter_m) for s, r in records.items()}
    return out


def _arm(
    plan: Plan, n: str, rec: dict[str, Any], tool_length_m: float, cup_diameter_m: float
) -> Arm:
    cup_r = max(0.5 * cup_diameter_m - 0.002, 0.005)
    jaws = Jaws.of(rec)
    length = float(rec.get("length_m", tool_length_m)) if rec else tool_length_m
    r = cup_r if not rec or jaws else max(0.5 * float(rec["cup_diameter_m"]) - 0.002, 0.005)
    T = np.asarray(plan.T_world_base[n], dtype=float)
    return Arm(n, T, length, r, model=plan.model_of(n), jaws=jaws)


class _Scene:
    """One plan as the checker replays it: the arms and their segments, each part's
    final, staged and grasp poses (the plan's frame applied from its own record: the
    assembly moved by ``T_world_assembly``, each part's frame its mesh's), and the
    grips read from its events. ``part_grasp`` is filled by ``grip_problems``."""

    def __init__(
        self,
        plan: Plan,
        sequence: DisassemblyRecord,
        assembly: Assembly,
        arms: ToolArms,
        grips: list[Grip],
    ) -> None:
        self.plan, self.sequence, self.tool_arms, self.grips = plan, sequence, arms, grips
        # Each arm with the tool it carries in the window of time replayed.
        self.arms = {n: arms.at(n, 0.0) for n in arms.arms}
        self.segs = {n: list(plan.segments(n)) for n in arms.arms}
        T_plan = np.asarray(sequence.T_world_assembly, dtype=float)
        self.names = [p.name for p in assembly.parts]
        self.bvhs = {p.name: bvh(p.mesh) for p in assembly.parts}
        self.radius = {p.name: float(np.linalg.norm(p.mesh.vertices, axis=1).max())
                       for p in assembly.parts}  # fmt: skip
        self.final = {p.name: T_plan @ p.T_world_part for p in assembly.parts}
        self.staged = {s.part: s.T_world_staged for s in plan.steps}
        # The racks' walls and the cell's obstacles stand still: parts that never move.
        self.walls = rack_walls(plan) | cell_obstacles(plan)
        self.bvhs |= {n: w.model for n, w in self.walls.items()}
        self.radius |= {n: w.radius_m for n, w in self.walls.items()}
        self.grasp = {s.part: s.grasp.T_part_tcp for s in plan.steps}
        self.by_part: dict[str, list[Grip]] = {}
        for g in grips:
            self.by_part.setdefault(g.part, []).append(g)
        self.widths = grip_widths(plan, grips)
        self.part_grasp: dict[tuple[str, float], NDArray[np.float64]] = {}

    def tcp_at(self, arm: str, t: float) -> NDArray[np.float64]:
        return self.tool_arms.at(arm, t).tcp(_q_at(self.segs[arm], t, HOME_Q))

    def grip_problems(self, pose_tol_m: float) -> list[str]:
        """The first grip of a part picks it at its staged pose with its step's grasp
        and lets go at its final pose; later grips (a holding arm regrasping) hold it
        there. Records each grip's grasp in ``part_grasp``."""
        out = []
        for p, gs in self.by_part.items():
            final = self.final[p]
            for k, g in enumerate(gs):
                T_on = self.tcp_at(g.arm, g.t_on)
                if k == 0:
                    if p not in self.staged:
                        out.append(f"part {p!r}: gripped but placed by no step")
                        continue
                    if np.abs(T_on - self.staged[p] @ self.grasp[p]).max() > 1e-3:
                        out.append(f"part {p!r}: arm {g.arm} grips it away from its staged pose")
                    self.part_grasp[(p, g.t_on)] = self.grasp[p]
                else:
                    self.part_grasp[(p, g.t_on)] = np.linalg.inv(final) @ T_on
                if not np.isfinite(g.t_off):
                    out.append(f"part {p!r}: suction never turned off")
                    continue
                T = self.tcp_at(g.arm, g.t_off) @ np.linalg.inv(self.part_grasp[(p, g.t_on)])
                err = float(np.linalg.norm(T[:3, 3] - final[:3, 3]))
                if err > pose_tol_m or np.abs(T[:3, :3] - final[:3, :3]).max() > 1e-3:
                    out.append(f"part {p!r} released {err * 1e3:.2f} mm from its final pose")
        return out

    def part_pose(self, name: str, t: float) -> tuple[NDArray[np.float64], str | None]:
        """The part's pose at time t and the arm holding it: staged, carried (tcp @
        inv(grasp)), or home."""
        gs = self.by_part.get(name, [])
        if not gs:
            return self.staged.get(name, self.final[name]), None
        if t < gs[0].t_on:
            return self.staged[name], None
        for g in gs:
            if g.t_on <= t <= g.t_off:
                T_grasp = self.part_grasp.get((name, g.t_on))
                if T_grasp is None:
                    return self.final[name], g.arm
                return self.tcp_at(g.arm, t) @ np.linalg.inv(T_grasp), g.arm
        return self.final[name], None

    def insert_problems(self, pose_tol_m: float) -> list[str]:
        """Insert motions follow the finishing path."""
        out = []
        for s in (s for ss in self.segs.values() for s in ss if s.kind == "insert"):
            if s.part is None:
                out.append(f"arm {s.arm}: an insert at {s.start_s:.2f} s carries no part")
                continue
            path = self.sequence.finishing_path(s.part)[:, :3, 3]
            inv = np.linalg.inv(self.grasp[s.part])
            p0, p1 = path[:-1], path[1:]
            d = p1 - p0
            arm = self.tool_arms.at(s.arm, s.start_s)
            for q in s.q:
                x = (arm.tcp(q) @ inv)[:3, 3]
                u = np.clip(((x - p0) * d).sum(1) / np.maximum((d * d).sum(1), 1e-18), 0, 1)
                gap = np.linalg.norm(p0 + u[:, None] * d - x, axis=1).min()
                if gap > pose_tol_m:
                    out.append(
                        f"part {s.part!r}: insert leaves its finishing path by {gap * 1e3:.2f} mm"
                    )
                    break
        return out

    def collision_problems(self, step_m: float, collision_m: float) -> tuple[list[str], int]:
        """Collisions, replayed at fine resolution over the whole plan; and the number of
        samples."""
        times = _sample_times(self.plan, self.arms, self.segs, step_m)
        out: list[str] = []
        reported: set[str] = set()

        def scene_of(t: NDArray[np.float64]) -> tuple[dict, dict]:
            arms = self.arms
            frames = {n: a.frames_many(q_along(self.segs[n], t, HOME_Q)) for n, a in arms.items()}
            shapes = {n: a.shapes(frames[n], widths_along(self.widths, n, t, a), collision_m)
                      for n, a in arms.items()}  # fmt: skip
            tcp = {n: frames[n][:, 6] @ arms[n].T_flange_tcp for n in arms}
            tracks = {p: self.track(p, t, tcp) for p in self.names}
            return shapes, tracks | {n: self.still(n, len(t)) for n in self.walls}

        scene = CollisionScene(scene_of, self.touching, self.carrying, self.bvhs, self.radius)
        for window in self.tool_arms.windows():  # each arm keeps one tool in each
            mid = 0.5 * (window[0] + window[1])
            self.arms = {n: self.tool_arms.at(n, mid) for n in self.arms}
            replay_collisions(window_times(times, window), scene, collision_m,
                              lambda what, t: _report(out, reported, what, t))  # fmt: skip
        return out, len(times)

    def touching(self, part: str, arm: str, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Where the arm's cup or pads may touch the part: 3 s around its grips."""
        near = np.zeros(len(t), dtype=bool)
        for g in self.by_part.get(part, []):
            if g.arm == arm:
                before = (g.t_on - 3.0 <= t) & (t <= g.t_on)
                near |= before | ((g.t_off <= t) & (t <= g.t_off + 3.0))
        return near

    def carrying(self, arm: str, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.isin(kind_along(self.segs[arm], t), ("lift", "carry"))

    def track(self, name: str, t: NDArray[np.float64], tcp: dict) -> PartTrack:
        """A part's poses at times t: staged before its first grip, carried (tcp @
        inv(grasp)) while gripped, else at its final pose."""
        gs = self.by_part.get(name, [])
        final = self.final[name]
        T = np.tile(final if gs else self.staged.get(name, final), (len(t), 1, 1))
        holder = np.full(len(t), None, dtype=object)
        if gs:
            T[t < gs[0].t_on] = self.staged[name]
        for g in reversed(gs):  # the first grip holding t wins
            inside = (g.t_on <= t) & (t <= g.t_off)
            T_grasp = self.part_grasp.get((name, g.t_on))
            T[inside] = final if T_grasp is None else tcp[g.arm][inside] @ np.linalg.inv(T_grasp)
            holder[inside] = g.arm
        return PartTrack(T, holder)

    def still(self, wall: str, n: int) -> PartTrack:
        """A rack's wall over n samples: where it stands, held by none."""
        T = np.tile(self.walls[wall].T_world_box, (n, 1, 1))
        return PartTrack(T, np.full(n, None, dtype=object))

    def pad_problems(self) -> list[str]:
        """Each pad touches the part it grips (within 1 mm) when the jaws close and open."""
        out = []
        dreq = coal.DistanceRequest()
        for g in self.grips:
            a = self.tool_arms.at(g.arm, g.t_on)
            if a.jaws is None:
                continue
            for t in (g.t_on, g.t_off) if np.isfinite(g.t_off) else (g.t_on,):
                T, _ = self.part_pose(g.part, t)
                ptf = coal.Transform3s(np.ascontiguousarray(T[:3, :3]),
                                       np.ascontiguousarray(T[:3, 3]))  # fmt: skip
                q = _q_at(self.segs[g.arm], t, HOME_Q)
                for nm, box, tf in a.tool_boxes(q, width_at(self.widths, g.arm, t, a)):
                    if not nm.startswith("pad"):
                        continue
                    d = coal.distance(box, tf, self.bvhs[g.part], ptf, dreq, coal.DistanceResult())
                    if d > 1e-3:
                        out.append(
                            f"arm {g.arm} {nm} {d * 1e3:.1f} mm off part {g.part!r} at {t:.2f} s"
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
