"""``plan_two_arm_assembly``: the paper's Alg. 3 and 4 for two arms.

Arm A places the first part and holds it; arm B places the second and holds
it while A lets go; and so on, alternating. Before any motion, the reach
report checks every part against both arms. Then per part a grasp is chosen
(ranked suction grasps whose tool stays free of the parts present while the
arm holds it, reachable all along the finishing path), every part is staged
beside its arm, and the placements are planned in order.

When a placement fails: its other IK branches (inside ``place_part``), then
its other grasps, then the other arm (roles swapped for that step, the
alternation continuing after it); each change re-stages the parts and
replans from the start, so the plan stays consistent and repeatable. When all
fail: ``NoPlanPossible`` naming the step and the causes. The disassembly
planner offers no second order, so no other order is tried.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.assembly.context import PRE_GRASP_M, ArmState, PlanContext
from furniplan.assembly.placement import StepFailure, place_part
from furniplan.assembly.reach import check_grasp_reach, check_part_distance
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Event, Grasp, Plan, Step
from furniplan.robot.grasps import explain_no_grasp, grasp_candidates
from furniplan.robot.workcell import Workcell, default_workcell
from furniplan.sequence.orientation import rotate_assembly
from furniplan.sequence.plan import DisassemblyPlan

_DEFAULT_CONFIG = PlanConfig()
_GRASPS_PER_ARM = 3


@dataclass
class _Choices:
    """What the current attempt uses: an arm per step, a grasp rank per part."""

    arms: dict[int, str] = field(default_factory=dict)
    grasp_rank: dict[str, int] = field(default_factory=dict)
    swapped: set[int] = field(default_factory=set)


class _Failure(Exception):
    def __init__(self, index: int, part: str, arm: str, cause: str) -> None:
        self.index, self.part, self.arm, self.cause = index, part, arm, cause
        super().__init__(cause)


def _in_plan_frame(assembly: Assembly, plan: DisassemblyPlan) -> Assembly:
    """The assembly as the disassembly plan has it (rotated for ``orientation="auto"``)."""
    name = plan.assembly_order[0]
    home = plan.finishing_path(name)[-1]
    if np.allclose(home, assembly.part(name).T_world_part, atol=1e-6):
        return assembly
    rotated = rotate_assembly(assembly, plan.T_world_assembly)
    if not np.allclose(home, rotated.part(name).T_world_part, atol=1e-6):
        raise ValueError("the disassembly plan does not belong to this assembly")
    return rotated


class _Grasps:
    """Ranked grasps per part, and per (part, arm) those reachable along the finishing path."""

    def __init__(self, ctx: PlanContext, contacts: object) -> None:
        self.ctx = ctx
        self.contacts = contacts
        self.all: dict[str, tuple[Grasp, ...]] = {}
        self._usable: dict[tuple[str, str], list[Grasp]] = {}

    def candidates(self, name: str) -> tuple[Grasp, ...]:
        if name not in self.all:
            ctx = self.ctx
            order = ctx.plan.assembly_order
            k = order.index(name)
            # The arm holds the part until the next part is home.
            present = tuple(n for n in order[: k + 2] if n != name)
            tool = ctx.workcell.tool
            cands = grasp_candidates(
                ctx.assembly.part(name),
                ctx.assembly,
                self.contacts,  # type: ignore[arg-type]
                cup_diameter_m=tool.cup_diameter_m,
                tool_length_m=tool.length_m,
                seed=ctx.config.seed,
                present=present,
                points_per_face=8,
            )
            if not cands:
                why = explain_no_grasp(
                    ctx.assembly.part(name),
                    ctx.assembly,
                    self.contacts,  # type: ignore[arg-type]
                    cup_diameter_m=tool.cup_diameter_m,
                    tool_length_m=tool.length_m,
                    present=present,
                )
                raise NoPlanPossible(f"no suction grasp for part {name!r}: {why}")
            self.all[name] = tuple(c.grasp for c in cands)
        return self.all[name]

    def usable(self, name: str, arm: str) -> list[Grasp]:
        """Grasps with which ``arm`` holds the part free of the floor, itself and the parts
        placed before, at its final pose and where its finishing path starts, and with
        IK along the path (coarsely), best first."""
        key = (name, arm)
        if key not in self._usable:
            ctx = self.ctx
            kin, coll = ctx.kin[arm], ctx.arms[arm]
            order = ctx.plan.assembly_order
            k = order.index(name)
            before = order[:k]
            meshes = [(ctx.shapes[n].model, ctx.plan.finishing_path(n)[-1]) for n in before]
            # While the arm holds this part, the next one comes home along its path.
            hold_meshes = list(meshes)
            if k + 1 < len(order):
                nxt = order[k + 1]
                nxt_path = ctx.plan.finishing_path(nxt)
                idx = np.unique(np.linspace(0, len(nxt_path) - 1, 12).round().astype(int))
                hold_meshes += [(ctx.shapes[nxt].model, nxt_path[i]) for i in idx]
            path = ctx.plan.finishing_path(name)
            picks = path[np.unique(np.linspace(0, len(path) - 1, 5).round().astype(int))]
            model = ctx.shapes[name].model

            def free_at(T_part: NDArray[np.float64], g: Grasp, obstacles: list) -> bool:
                carried = [(model, T_part)]
                return any(
                    not coll.in_collision(s.q, meshes=obstacles, carried=carried)
                    for s in kin.ik(T_part @ g.T_part_tcp)
                )

            out = []
            for g in self.candidates(name):
                if (
                    all(kin.ik(T @ g.T_part_tcp) for T in picks)
                    and free_at(path[-1], g, hold_meshes)
                    and free_at(path[0], g, meshes)
                    and _stable(ctx, name, g)
                ):
                    out.append(g)
                if len(out) >= _GRASPS_PER_ARM:
                    break
            self._usable[key] = out
        return self._usable[key]


def _stable(ctx: PlanContext, name: str, grasp: Grasp) -> bool:
    from furniplan.assembly.staging import resting_rotation

    try:
        resting_rotation(ctx.assembly.part(name), grasp)
    except NoPlanPossible:
        return False
    return True


def _stage(
    ctx: PlanContext,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
) -> dict[str, NDArray[np.float64]]:
    from furniplan.assembly.staging import StagingLimits, stage_parts

    wc = ctx.workcell

    def reachable(arm: str, T_world_tcp: NDArray[np.float64]) -> bool:
        kin = ctx.kin[arm]
        T_pre = T_world_tcp.copy()
        T_pre[:3, 3] -= PRE_GRASP_M * T_world_tcp[:3, 2]
        T_up = T_world_tcp.copy()
        T_up[2, 3] += PRE_GRASP_M
        coll = ctx.arms[arm]
        for sol in kin.ik(T_world_tcp):
            if coll.hits_floor(sol.q) or coll.self_collides(sol.q):
                continue
            same = [s for T in (T_pre, T_up) for s in kin.ik(T, sol.q) if s.branch == sol.branch]
            if len(same) >= 2:
                return True
        return False

    limits = StagingLimits(
        reach_m=wc.arm.reach_m(0.0),
        shoulder_height_m=wc.arm.d1,
        tool_length_m=wc.tool.length_m,
    )
    order = ctx.plan.assembly_order
    return stage_parts(
        ctx.assembly,
        order,
        arms,
        grasps,
        {a: wc.mount(a).T_world_base for a in wc.arm_names},
        limits=limits,
        reachable=reachable,
        disassembly=ctx.plan,
    )


def _arms_for(order: tuple[str, ...], choices: _Choices, names: tuple[str, ...]) -> list[str]:
    """The placing arm of every step: alternate, except where a step was swapped."""
    out: list[str] = []
    for i in range(len(order)):
        if i in choices.arms:
            out.append(choices.arms[i])
        elif not out:
            out.append(names[0])
        else:
            out.append(names[1] if out[-1] == names[0] else names[0])
    return out


def _attempt(
    ctx: PlanContext,
    grasps: _Grasps,
    choices: _Choices,
    staging: Mapping[str, NDArray[np.float64]] | None,
) -> tuple[list[Step], list[Event]]:
    order = ctx.plan.assembly_order
    arms = _arms_for(order, choices, ctx.workcell.arm_names)
    chosen: dict[str, Grasp] = {}
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        usable = grasps.usable(name, arm)
        rank = choices.grasp_rank.get(name, 0)
        if rank >= len(usable):
            raise _Failure(
                i, name, arm,
                f"no further grasp of part {name!r} that arm {arm} reaches all along its "
                f"finishing path ({len(usable)} tried)",
            )  # fmt: skip
        chosen[name] = usable[rank]
    with ctx.stats.timed("staging"):
        if staging is None:
            try:
                staged = _stage(ctx, dict(zip(order, arms, strict=True)), chosen)
            except NoPlanPossible as err:
                bad = next((k for k, n in enumerate(order) if repr(n) in err.reason), 0)
                raise _Failure(bad, order[bad], arms[bad], err.reason) from None
        else:
            staged = {n: np.asarray(staging[n], dtype=float) for n in order}
    states = {a: ArmState(ctx.workcell.home(a)) for a in ctx.workcell.arm_names}
    placed: dict[str, NDArray[np.float64]] = {}
    waiting = dict(staged)
    steps: list[Step] = []
    events: list[Event] = []
    t = 0.0
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        try:
            res = place_part(
                ctx, i, name, arm, chosen[name], staged[name], states, placed, waiting, t,
                last=i == len(order) - 1,
            )  # fmt: skip
        except StepFailure as err:
            raise _Failure(i, name, arm, err.cause) from None
        steps.append(
            Step(i, name, arm, res.hold_arm, chosen[name], staged[name], res.segments,
                 res.start_s, res.end_s)
        )  # fmt: skip
        events += res.events
        states = res.states
        placed[name] = ctx.plan.finishing_path(name)[-1]
        del waiting[name]
        t = res.end_s
    return steps, events


def plan_two_arm_assembly(
    assembly: Assembly,
    disassembly_plan: DisassemblyPlan,
    workcell: Workcell | None = None,
    config: PlanConfig = _DEFAULT_CONFIG,
    *,
    contacts: object = None,
    staging: Mapping[str, NDArray[np.float64]] | None = None,
) -> Plan:
    """Plan both arms' motions to assemble ``assembly`` in the order of ``disassembly_plan``.

    workcell: the arms and tools (default: the paper's cell, ``default_workcell()``).
    contacts: the contact graph (for grasp explanations; analysed when omitted).
    staging: part → (4, 4) staged ``T_world_part`` (default: ``stage_parts``).
    Raises ``NoPlanPossible`` naming the failing step and its cause.
    """
    t_start = time.perf_counter()
    workcell = default_workcell() if workcell is None else workcell
    assembly = _in_plan_frame(assembly, disassembly_plan)
    if contacts is None:
        from furniplan.geometry.contacts import analyse_contacts

        contacts = analyse_contacts(assembly, config.tolerances)
    ctx = PlanContext(assembly, disassembly_plan, workcell, config)
    order = disassembly_plan.assembly_order
    grasps = _Grasps(ctx, contacts)
    with ctx.stats.timed("reach"):
        check_part_distance(assembly, disassembly_plan, workcell)
        for name in order:
            check_grasp_reach(name, grasps.candidates(name), disassembly_plan, workcell)

    choices = _Choices()
    history: dict[int, list[str]] = {}
    deadline = time.monotonic() + config.timeout_s
    while True:
        try:
            steps, events = _attempt(ctx, grasps, choices, staging)
            break
        except _Failure as f:
            history.setdefault(f.index, []).append(f"arm {f.arm}: {f.cause}")
            if time.monotonic() > deadline:
                raise NoPlanPossible(_failure_text(f, history)) from None
            if not _next_choice(ctx, grasps, choices, f):
                raise NoPlanPossible(_failure_text(f, history)) from None
            ctx.stats.restarts += 1
    stats = _stats(ctx, time.perf_counter() - t_start)
    return Plan(
        status="planned",
        assembly=assembly.name,
        source=assembly.source,
        arm_model=workcell.arm.name,
        T_world_base={a: workcell.mount(a).T_world_base.copy() for a in workcell.arm_names},
        disassembly=disassembly_plan,
        steps=tuple(steps),
        events=tuple(sorted(events, key=lambda e: e.time_s)),
        stats=stats,
    )


def _next_choice(ctx: PlanContext, grasps: _Grasps, choices: _Choices, f: _Failure) -> bool:
    """Change the failing step's grasp, else its arm; False when both are used up."""
    usable = grasps.usable(f.part, f.arm)
    rank = choices.grasp_rank.get(f.part, 0)
    if rank + 1 < len(usable):
        choices.grasp_rank[f.part] = rank + 1
        return True
    if f.index in choices.swapped:
        return False
    choices.swapped.add(f.index)
    choices.arms[f.index] = ctx.other(f.arm)
    choices.grasp_rank[f.part] = 0
    # Later steps keep alternating from the swapped one.
    for k in [k for k in choices.arms if k > f.index]:
        del choices.arms[k]
    return True


def _failure_text(f: _Failure, history: Mapping[int, list[str]]) -> str:
    tried = history.get(f.index, [])
    causes = "; ".join(dict.fromkeys(tried[-4:]))
    return f"step {f.index + 1} (placing part {f.part!r}) failed: {causes}"


def _stats(ctx: PlanContext, total_s: float) -> dict[str, float]:
    s = ctx.stats
    out: dict[str, float] = {
        "rrt_queries": float(s.rrt_queries),
        "rrt_failures": float(s.rrt_failures),
        "direct_joint_paths": float(s.direct_paths),
        "collision_checks": float(s.counters.checks),
        "restarts": float(s.restarts),
        "planning_time_s": total_s,
    }
    for phase, n in s.counters.by_phase.items():
        out[f"checks_{phase}"] = float(n)
    for phase, t in s.time_s.items():
        out[f"time_{phase}_s"] = t
    out["pair_tests"] = float(sum(a.pair_tests for a in ctx.arms.values()))
    return out


__all__ = ["plan_two_arm_assembly"]
