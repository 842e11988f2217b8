"""``plan_two_arm_assembly``: the paper's Alg. 3 and 4 for two arms.

Arm A places the first part and holds it; arm B places the second and holds
it while A lets go; and so on, alternating. Before any motion, the reach
report checks every part against both arms. Then per part a grasp is chosen
(ranked suction grasps whose tool is free of the parts placed before, those
also free of the next part first, tool pointing away from the arm's base or
down; reachable all along the finishing path), every part is staged beside
its arm, and the placements are planned in order. A holding arm that stands
in the next part's way moves its grip to a placed part out of the way
(``regrasp``, the paper's future-work grasp planner).

When a placement fails: its other IK branches (inside ``place_part``), then a
regrasp by the holding arm before it (only when that arm may be in the way and
has not already tried), then the step's other grasps (passing over those whose
every insert the holding arm surely blocks where it stands), then (early in the
order, once) starting with arm B, then the other arm for that step (roles
swapped, the alternation continuing after it). Each change replans from
the start, reusing every placement whose inputs did not change (or whose
motions keep clear of the parts staged elsewhere). When all fail, the
disassembly planner is asked for another order that avoids the failed
placement (the paper's loop, ``forbidden``); ``NoPlanPossible`` names every
order's failing step and causes when it has none left.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan.assembly.context import PRE_GRASP_M, ArmState, PlanContext
from furniplan.assembly.grasp_drops import ArmAtPart, Drops, drop_cause
from furniplan.assembly.graspable import check_graspable, workcell_for
from furniplan.assembly.next_arm import NextArm, blocked_by, next_arm_paths
from furniplan.assembly.placement import PlacementResult, StepFailure, place_part
from furniplan.assembly.reach import check_grasp_reach, check_part_distance
from furniplan.assembly.regrasp import ALL_POINTS, spread_points
from furniplan.assembly.staging import StagingLimits, stage_parts, staging_height_problem
from furniplan.config import PlanConfig
from furniplan.deadline import deadline_for, timeout_error
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.rotate import rotate_assembly
from furniplan.motion.joint_path import path_states
from furniplan.plan import Event, Plan, Step
from furniplan.robot.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool
from furniplan.robot.tool_grasps import friction_of, no_tool_grasp_proof, tool_grasps
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.sequence.planner import plan_disassembly

_LOG = logging.getLogger(__name__)
_DEFAULT_CONFIG = PlanConfig()
_GRASPS_PER_ARM = 4
_POINTS_PER_FACE = 24
# Preferences added to the grasp score when ranking grasps for one arm.
W_AWAY = 0.5
W_DOWN = 0.25
W_KEEP_CLEAR = 1.0
W_HIGH = 0.6
W_NEAR = 0.5


@dataclass
class _Choices:
    """What the current attempt uses: an arm per step, a grasp rank per part."""

    arms: dict[int, str] = field(default_factory=dict)
    grasp_rank: dict[str, int] = field(default_factory=dict)
    swapped: set[int] = field(default_factory=set)
    flipped: bool = False  # the first step's arm is the second arm
    # Steps after which the holding arm must regrasp; and those where it did.
    regrasp: set[int] = field(default_factory=set)
    regrasped: set[int] = field(default_factory=set)
    # Steps whose holding arm tried to regrasp and found no grip: asking again is futile.
    regrasp_failed: set[int] = field(default_factory=set)
    # Whether a grasp was passed over unplanned (judged by the holder's pose in an
    # earlier attempt): a refusal after that is not proven.
    passed_over: bool = False


class _Failure(Exception):
    """Step ``index`` (``part`` by ``arm``) failed; ``budget``, ``other_arm``: see
    StepFailure."""

    def __init__(
        self,
        index: int,
        part: str,
        arm: str,
        cause: str,
        budget: bool = False,
        other_arm: bool = True,
    ) -> None:
        self.index, self.part, self.arm, self.cause = index, part, arm, cause
        self.budget = budget
        self.other_arm = other_arm  # the holding arm may be in the way
        self.holder: tuple[str, NDArray[np.float64]] | None = None  # (arm, q) holding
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
    """Ranked grasps per part and tool, and per (part, arm) those reachable along the
    finishing path. Each arm grasps with its own tool."""

    def __init__(self, ctx: PlanContext, contacts: object) -> None:
        self.ctx = ctx
        self.contacts = contacts
        self.all: dict[tuple[str, str], tuple[Grasp, ...]] = {}
        self._scores: dict[tuple[str, str], tuple[float, ...]] = {}
        self._usable: dict[tuple[str, str], list[Grasp]] = {}
        self.drops: dict[tuple[str, str], Drops] = {}
        self.why_none: dict[tuple[str, str], str] = {}
        # Whether that reason is a fact of the part and tool, not the end of a sample.
        self.none_proven: dict[tuple[str, str], bool] = {}

    def _find(self, name: str, present: tuple[str, ...], arm: str) -> tuple:
        return tool_grasps(
            self.ctx.workcell.tool_of(arm),
            self.ctx.assembly.part(name),
            self.ctx.assembly,
            self.contacts,  # type: ignore[arg-type]
            seed=self.ctx.config.seed,
            present=present,
            points_per_face=ALL_POINTS,
            friction=friction_of(self.ctx.config),
        )

    def _spread(self, name: str, present: tuple[str, ...], arm: str) -> list:
        """Candidates at points spread over each face, best first."""
        spread = spread_points(self._find(name, present, arm), _POINTS_PER_FACE)
        return sorted(
            (c for pts in spread.values() for spins in pts for c in spins), key=lambda c: -c.score
        )

    def candidates(self, name: str, arm: str) -> tuple[Grasp, ...]:
        """Grasps by ``arm``'s tool free of the parts placed before; those also free of
        the next part (which comes home while the arm holds this one) score higher.
        Empty when there is none (``why_none`` says why)."""
        key = (name, self.ctx.workcell.tool_of(arm).name)
        if key not in self.all:
            ctx = self.ctx
            order = ctx.plan.assembly_order
            k = order.index(name)
            present = tuple(order[:k])
            cands = self._spread(name, present, arm)
            if not cands:
                self.why_none[key], self.none_proven[key] = no_tool_grasp_proof(
                    ctx.workcell.tool_of(arm),
                    ctx.assembly.part(name),
                    ctx.assembly,
                    self.contacts,  # type: ignore[arg-type]
                    present=present,
                    friction=friction_of(ctx.config),
                )
            keep = set()
            if cands and k + 1 < len(order):
                nxt = self._find(name, order[: k + 2], arm)
                keep = {c.grasp.T_part_tcp.tobytes() for c in nxt}
            self.all[key] = tuple(c.grasp for c in cands)
            self._scores[key] = tuple(
                c.score + (W_KEEP_CLEAR if c.grasp.T_part_tcp.tobytes() in keep else 0.0)
                for c in cands
            )
        return self.all[key]

    def no_grasp_text(self, name: str) -> tuple[str, bool] | None:
        """Why no arm's tool has a grasp of part ``name`` here and whether that is
        proven, or None when one has."""
        whys, proven = [], True
        for arm in self.ctx.workcell.arm_names:
            if self.candidates(name, arm):
                return None
            key = (name, self.ctx.workcell.tool_of(arm).name)
            whys.append(self.why_none[key])
            proven &= self.none_proven[key]
        return f"no grasp for part {name!r}: " + "; ".join(dict.fromkeys(whys)), proven

    def for_arm(self, name: str, arm: str) -> list[Grasp]:
        """The part's grasps, best first for ``arm``: the grasp score plus a preference
        for a tool axis pointing away from the arm's base (the arm reaches over the
        part rather than folding back on itself) and down."""
        grasps = self.candidates(name, arm)
        scores = self._scores[(name, self.ctx.workcell.tool_of(arm).name)]
        T_final = self.ctx.plan.finishing_path(name)[-1]
        base = self.ctx.workcell.mount(arm).T_world_base[:3, 3]
        centre = T_final[:3, :3] @ self.ctx.shapes[name].centre + T_final[:3, 3]
        away = centre[:2] - base[:2]
        away /= max(float(np.linalg.norm(away)), 1e-9)
        bounds = self.ctx.assembly.part(name).bounds
        lo, hi = bounds[:, 2]
        size = max(float(np.linalg.norm(bounds[1] - bounds[0])), 1e-9)
        reach_centre = float(np.linalg.norm(centre[:2] - base[:2]))
        keyed = []
        for k, (g, sc) in enumerate(zip(grasps, scores, strict=True)):
            T = T_final @ g.T_part_tcp
            z = T[:3, 2]
            # High on the part: nearer the opening the arm comes in from.
            high = (T[2, 3] - lo) / max(hi - lo, 1e-9)
            # Near the arm's base: a big part is not held at the end of a long reach.
            near = (reach_centre - float(np.linalg.norm(T[:2, 3] - base[:2]))) / size
            bonus = (
                W_AWAY * float(z[:2] @ away) + W_DOWN * float(-z[2]) + W_HIGH * high + W_NEAR * near
            )
            keyed.append((-(sc + bonus), k, g))
        keyed.sort(key=lambda e: (e[0], e[1]))
        # Distinct cup points first, then the other spins of the same points.
        seen: set[bytes] = set()
        first: list[Grasp] = []
        later: list[Grasp] = []
        for _, _, g in keyed:
            point = np.round(g.T_part_tcp[:3, 3], 4).tobytes()
            (later if point in seen else first).append(g)
            seen.add(point)
        return first + later

    def usable(self, name: str, arm: str) -> list[Grasp]:
        """Grasps with which ``arm`` holds the part free of the floor, itself and the parts
        placed before, at its final pose and where its finishing path starts, and with
        IK along the path (coarsely), best first."""
        key = (name, arm)
        if key not in self._usable:
            ctx = self.ctx
            order = ctx.plan.assembly_order
            k = order.index(name)
            placed = [(n, ctx.shapes[n].model, ctx.plan.finishing_path(n)[-1]) for n in order[:k]]
            # While the arm holds this part, the next one comes home along its path.
            hold_meshes = [(geom, T) for _, geom, T in placed]
            if k + 1 < len(order):
                nxt = order[k + 1]
                nxt_path = ctx.plan.finishing_path(nxt)
                idx = np.unique(np.linspace(0, len(nxt_path) - 1, 12).round().astype(int))
                hold_meshes += [(ctx.shapes[nxt].model, nxt_path[i]) for i in idx]
            path = ctx.plan.finishing_path(name)
            poses = path[np.unique(np.linspace(0, len(path) - 1, 5).round().astype(int))]
            check = self._arm_at_part(name, arm, poses, placed)
            drops = self.drops[key] = Drops()
            # Grasps that also leave the next part's way free come first; the others
            # need the holding arm to regrasp before the next placement.
            good: list[Grasp] = []
            fallback: list[Grasp] = []
            for g in self.for_arm(name, arm):
                if len(good) >= _GRASPS_PER_ARM:
                    break
                command_deadline.check(
                    f"grasps of {name!r} for arm {arm!r}: {sum(drops.causes.values())} dropped, "
                    f"{len(good) + len(fallback)} usable"
                )
                if drop_cause(check, g, drops) is not None:
                    continue
                if check.free_at(path[-1], g, hold_meshes):
                    good.append(g)
                elif len(fallback) < _GRASPS_PER_ARM:
                    fallback.append(g)
            self._usable[key] = (good + fallback)[:_GRASPS_PER_ARM]
        return self._usable[key]

    def _arm_at_part(
        self, name: str, arm: str, poses: NDArray[np.float64], placed: list
    ) -> ArmAtPart:
        ctx, wc = self.ctx, self.ctx.workcell
        return ArmAtPart(
            kin=ctx.kin[arm],
            coll=ctx.arms[arm],
            poses=poses,
            placed=placed,
            carried=ctx.shapes[name].model,
            staging_problem=partial(_staging_problem, ctx, name, arm),
            floor_z=wc.floor_z,
            shoulder=wc.shoulder_centre(arm),
            tool_length_m=wc.tool_of(arm).length_m,
            coll_for_grip=partial(ctx.arm_model, arm),
        )

    def held_in_no_order(self, name: str) -> str | None:
        """Why no arm can hold part ``name`` at its final pose whatever the order, or
        None: every grasp sampled on its faces with nothing else placed (when the most
        faces are exposed) is out of reach there, puts the arm into the floor or
        itself, or leaves the part nowhere to wait. None of that depends on the order."""
        final = self.ctx.plan.finishing_path(name)[-1:]
        texts = {}
        for arm in self.ctx.workcell.arm_names:
            grasps = [c.grasp for c in self._spread(name, (), arm)]
            check = self._arm_at_part(name, arm, final, [])
            drops = Drops()
            for k, g in enumerate(grasps):
                command_deadline.check(f"{k} of {len(grasps)} grasps of {name!r} for arm {arm!r}")
                if drop_cause(check, g, drops) is None:
                    return None
            texts[arm] = (drops.text(name, f"arm {arm}"), drops.text(name, "either arm"))
        alike = {both for _, both in texts.values()}
        why = alike.pop() if len(alike) == 1 else "; ".join(one for one, _ in texts.values())
        return why + "; no assembly order can change that"

    def none_usable(self, name: str, arm: str) -> str:
        """Why ``usable(name, arm)`` is empty, with numbers."""
        if not self.candidates(name, arm):
            tool = self.ctx.workcell.tool_of(arm)
            return f"arm {arm}'s {tool.label}: {self.why_none[(name, tool.name)]}"
        self.usable(name, arm)
        return self.drops[(name, arm)].text(name, f"arm {arm}")


def _staging_problem(ctx: PlanContext, name: str, arm: str, grasp: Grasp) -> str | None:
    """Why part ``name`` cannot wait for ``arm`` lying grasp face up, or None."""
    return staging_height_problem(
        ctx.assembly.part(name), grasp, ctx.workcell.mount(arm).T_world_base, _limits(ctx, arm)
    )


def _limits(ctx: PlanContext, arm: str) -> StagingLimits:
    wc = ctx.workcell
    tool = wc.tool_of(arm)
    # Parallel jaws reach below the TCP to their fingertips: those stay off the floor.
    below = 0.5 * tool.pad_length_m if isinstance(tool, ParallelJawTool) else 0.0
    return StagingLimits(
        reach_m=wc.arm.reach_m(0.0),
        shoulder_height_m=wc.arm.d1,
        tool_length_m=tool.length_m,
        tip_below_tcp_m=below,
        jaws=tool if isinstance(tool, ParallelJawTool) else None,
    )


def _stage(
    ctx: PlanContext,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
) -> dict[str, NDArray[np.float64]]:
    """Where the parts wait for these arms and grasps (the same answer, or the same
    ``NoPlanPossible``, whenever an attempt asks again)."""
    key = repr(sorted(arms.items())).encode() + b"".join(
        grasps[n].T_part_tcp.tobytes() + repr(grasps[n].width_m).encode() for n in sorted(grasps)
    )
    known = ctx.staging_cache.get(key)
    if known is None:
        try:
            known = ctx.staging_cache[key] = _stage_parts(ctx, arms, grasps)
        except NoPlanPossible as err:
            known = ctx.staging_cache[key] = err
    if isinstance(known, Exception):
        raise known
    return dict(known)


def _stage_parts(
    ctx: PlanContext,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
) -> dict[str, NDArray[np.float64]]:
    wc = ctx.workcell

    def reachable(arm: str, T_world_tcp: NDArray[np.float64], grasp: Grasp) -> bool:
        kin = ctx.kin[arm]
        T_pre = T_world_tcp.copy()
        T_pre[:3, 3] -= PRE_GRASP_M * T_world_tcp[:3, 2]
        T_up = T_world_tcp.copy()
        T_up[2, 3] += PRE_GRASP_M
        coll = ctx.arm_model(arm, grasp.width_m)
        for sol in kin.ik(T_world_tcp):
            if coll.hits_floor(sol.q) or coll.self_collides(sol.q):
                continue
            same = [s for T in (T_pre, T_up) for s in kin.ik(T, sol.q) if s.branch == sol.branch]
            if len(same) >= 2:
                return True
        return False

    order = ctx.plan.assembly_order
    return stage_parts(
        ctx.assembly,
        order,
        arms,
        grasps,
        {a: wc.mount(a).T_world_base for a in wc.arm_names},
        limits={a: _limits(ctx, a) for a in wc.arm_names},
        reachable=reachable,
        disassembly=ctx.plan,
    )


def _arms_for(order: tuple[str, ...], choices: _Choices, names: tuple[str, ...]) -> list[str]:
    """The placing arm of every step: alternate (from the first arm, or the second
    when flipped), except where a step was swapped."""
    out: list[str] = []
    for i in range(len(order)):
        if i in choices.arms:
            out.append(choices.arms[i])
        elif not out:
            out.append(names[1] if choices.flipped else names[0])
        else:
            out.append(names[1] if out[-1] == names[0] else names[0])
    return out


def _step_key(
    index: int,
    name: str,
    arm: str,
    grasp: Grasp,
    states: Mapping[str, ArmState],
    placed: Mapping[str, NDArray[np.float64]],
    waiting: Mapping[str, NDArray[np.float64]],
    t: float,
    next_part: str | None,
    regrasp: bool,
) -> bytes:
    """Everything a placement depends on, as bytes: equal keys give equal placements
    (the planning is deterministic), so a restart reuses the steps it did not change."""
    out = [f"{index}|{name}|{arm}|{next_part}|{regrasp}|{t!r}|".encode()]
    out.append(np.asarray(grasp.T_part_tcp, dtype=float).tobytes())
    for a in sorted(states):
        st = states[a]
        out.append(a.encode() + st.q.tobytes())
        if st.holding is not None:
            out.append(st.holding[0].encode() + np.asarray(st.holding[1], float).tobytes())
    for group in (placed, waiting):
        for n in sorted(group):
            out.append(n.encode() + np.asarray(group[n], dtype=float).tobytes())
        out.append(b"/")
    return b"".join(out)


_CARRYING = ("lift", "carry", "insert")


def _next_arm(ctx: PlanContext, grasps: _Grasps, name: str, arm: str) -> NextArm:
    """The ways ``arm`` brings part ``name`` home with its usable grasps, the best
    first (not the attempt's choice: a placement then does not depend on the next
    step's grasp, and a restart that changes only that grasp reuses it)."""
    return next_arm_paths(ctx, name, arm, grasps.usable(name, arm))


def _clear_of(
    ctx: PlanContext,
    res: PlacementResult,
    parts: Mapping[str, NDArray[np.float64]],
    grasp: Grasp,
) -> bool:
    """Whether every motion of a placement (both arms, and the part carried with
    ``grasp``) keeps clear of ``parts`` (name -> T_world_part), checked at the
    motion step (floor and self again too: they were free, and stay so)."""
    if not parts:
        return True
    if any(isinstance(ctx.workcell.tool_of(a), ParallelJawTool) for a in ctx.workcell.arm_names):
        return False  # the fingers' widths along the old motions are not kept: replan
    T_tcp_part = np.asarray(np.linalg.inv(grasp.T_part_tcp), dtype=np.float64)
    with ctx.stats.timed("recheck"):
        for seg in res.segments:
            carried = (seg.part, T_tcp_part) if seg.kind in _CARRYING and seg.part else None
            scene = ctx.scene(seg.arm, None, parts, phase="recheck", carried=carried,
                              carried_free=carried is not None)  # fmt: skip
            extra = 0.0 if carried is None else ctx.part_reach_m(seg.part or "", T_tcp_part)
            states = path_states(seg.q, ctx.resolution_rad(seg.arm, extra))
            if scene.first_invalid(np.vstack([seg.q[:1], states])) >= 0:
                return False
    return True


def _attempt(
    ctx: PlanContext,
    grasps: _Grasps,
    choices: _Choices,
    staging: Mapping[str, NDArray[np.float64]] | None,
    cache: dict[bytes, PlacementResult | StepFailure],
    moved_cache: dict[bytes, tuple[dict[str, NDArray[np.float64]], PlacementResult]],
) -> tuple[list[Step], list[Event]]:
    order = ctx.plan.assembly_order
    arms = _arms_for(order, choices, ctx.workcell.arm_names)
    chosen: dict[str, Grasp] = {}
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        usable = grasps.usable(name, arm)
        rank = choices.grasp_rank.get(name, 0)
        if not usable:
            raise _Failure(i, name, arm, grasps.none_usable(name, arm))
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
    choices.regrasped.clear()
    choices.regrasp_failed.clear()
    states = {a: ArmState(ctx.workcell.home(a)) for a in ctx.workcell.arm_names}
    placed: dict[str, NDArray[np.float64]] = {}
    waiting = dict(staged)
    steps: list[Step] = []
    events: list[Event] = []
    t = 0.0
    for i, (name, arm) in enumerate(zip(order, arms, strict=True)):
        command_deadline.check(f"{i} of {len(order)} parts placed in this attempt")
        nxt = order[i + 1] if i + 1 < len(order) else None
        # The next arm: this arm holds where it can come in.
        after = b"" if nxt is None else arms[i + 1].encode()
        key = _step_key(i, name, arm, chosen[name], states, placed, waiting, t, nxt,
                        i in choices.regrasp) + after  # fmt: skip
        res = cache.get(key)
        loose = _step_key(i, name, arm, chosen[name], states, placed, {}, t, nxt,
                          i in choices.regrasp) + after  # fmt: skip
        loose += "|".join(sorted(waiting)).encode()
        if res is None and loose in moved_cache:
            # The same step with some other waiting parts staged elsewhere: reuse it
            # if its motions keep clear of them where they are now.
            old_waiting, old_res = moved_cache[loose]
            moved = {n: T for n, T in waiting.items() if not np.array_equal(T, old_waiting[n])}
            if name not in moved and _clear_of(ctx, old_res, moved, chosen[name]):
                res = cache[key] = old_res
        if res is None:
            try:
                res = place_part(
                    ctx, i, name, arm, chosen[name], staged[name], states, placed, waiting, t,
                    last=i == len(order) - 1, next_part=nxt, regrasp=i in choices.regrasp,
                    next_arm=None if nxt is None else _next_arm(ctx, grasps, nxt, arms[i + 1]),
                )  # fmt: skip
            except StepFailure as err:
                res = err
            cache[key] = res
            if isinstance(res, PlacementResult):
                moved_cache[loose] = (dict(waiting), res)
        if isinstance(res, StepFailure):
            _LOG.debug("step %d (%s, arm %s) failed: %s", i + 1, name, arm, res.cause)
            failure = _Failure(i, name, arm, res.cause, res.budget, res.other_arm)
            held = states[ctx.other(arm)]
            if held.holding is not None:
                failure.holder = (ctx.other(arm), held.q)
            raise failure
        _LOG.debug("step %d (%s, arm %s) placed, regrasp: %s", i + 1, name, arm, res.regrasped)
        if res.regrasped:
            choices.regrasped.add(i)
        if res.regrasp_failed:
            choices.regrasp_failed.add(i)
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
    resequence: bool = True,
    check_tools: bool = True,
) -> Plan:
    """Plan both arms' motions to assemble ``assembly`` in the order of ``disassembly_plan``.

    workcell: the arms and tools (default: the paper's cell with the tools of
        ``config.tools``, a cup of ``config.cup_diameter_m``).
    contacts: the contact graph of ``assembly`` as given (for grasp explanations;
        analysed when omitted).
    staging: part → (4, 4) staged ``T_world_part`` (default: ``stage_parts``).
    resequence: when a step fails for every grasp and arm, ask the disassembly
        planner for another order that avoids it (the paper's loop), until it
        has none or ``config.timeout_s`` has passed.
    check_tools: first refuse at once a part no tool grasps even alone.
    Raises ``NoPlanPossible`` naming the failing steps and their causes when
    every failure was proven, ``BudgetExhausted`` when a joint-space search or
    the resequencing's removal search ran out of its sampling budget, and
    ``PlanningTimeout`` (what was tried) when ``config.timeout_s`` or the
    command's deadline passes first.
    """
    t_start = time.perf_counter()
    deadline = deadline_for(config.timeout_s)
    if workcell is None:
        workcell = workcell_for(config)
    if check_tools:
        check_graspable(assembly, config, workcell)
    forbidden: set[tuple[frozenset[str], str]] = set()
    failures: list[str] = []
    budget = False
    plan = disassembly_plan
    while True:
        try:
            return _plan_order(assembly, plan, workcell, config, contacts, staging, deadline,
                               t_start, len(failures))  # fmt: skip
        except _OrderFailed as err:
            failures.append(f"order {len(failures) + 1}: {err.reason}")
            budget |= err.budget
            if not resequence:
                raise _refusal(_orders_text(failures), budget) from None
            # Out of time is not a proof: exit 3, saying what was tried.
            if time.monotonic() > deadline:
                raise timeout_error(config.timeout_s, _orders_text(failures)) from None
            order = plan.assembly_order
            forbidden.add((frozenset(order[: err.index + 1]), order[err.index]))
            try:
                plan = plan_disassembly(
                    assembly,
                    replace(config, timeout_s=deadline - time.monotonic()),
                    contacts=contacts if _as_loaded(plan) else None,
                    forbidden=frozenset(forbidden),
                )
            except BudgetExhausted as seq_err:
                # Another order may exist past the sequence search's sampling budget.
                text = (
                    _orders_text(failures)
                    + "; no other assembly order was found, not proven impossible: "
                    + str(seq_err)
                )
                raise BudgetExhausted(text, seq_err.phase, text) from None
            except PlanningTimeout:
                raise timeout_error(config.timeout_s, _orders_text(failures)) from None
            except NoPlanPossible as seq_err:
                raise _refusal(
                    _orders_text(failures)
                    + "; no other assembly order avoids the placements that failed: "
                    + seq_err.reason,
                    budget,
                ) from None


def _refusal(reason: str, budget: bool) -> NoPlanPossible | BudgetExhausted:
    """ "No Plan Possible" when every failure was proven; else no plan found, not proven."""
    if not budget:
        return NoPlanPossible(reason)
    return BudgetExhausted(
        f"{reason}; not proven impossible: a sampling budget ended it (a joint-space "
        "search's checks, the jaw grasps sampled, or a grasp passed over as blocked by "
        "where the holding arm stood in an earlier attempt)",
        "planning both arms",
        reason,
    )


def _as_loaded(plan: DisassemblyPlan) -> bool:
    return bool(np.allclose(plan.T_world_assembly, np.eye(4), atol=1e-9))


class _OrderFailed(NoPlanPossible):
    """No arm plan for this order: step ``index`` fails for every choice (``budget``:
    some choice failed only for a sampling budget)."""

    def __init__(self, reason: str, index: int, budget: bool = False) -> None:
        super().__init__(reason)
        self.index = index
        self.budget = budget


def _plan_order(
    assembly: Assembly,
    disassembly_plan: DisassemblyPlan,
    workcell: Workcell,
    config: PlanConfig,
    contacts: object,
    staging: Mapping[str, NDArray[np.float64]] | None,
    deadline: float,
    t_start: float,
    orders_failed: int,
) -> Plan:
    as_loaded = _as_loaded(disassembly_plan)
    assembly = _in_plan_frame(assembly, disassembly_plan)
    if contacts is None or not as_loaded:
        from furniplan.geometry.contacts import analyse_contacts

        contacts = analyse_contacts(assembly, config.tolerances)
    ctx = PlanContext(assembly, disassembly_plan, workcell, config, contacts)
    order = disassembly_plan.assembly_order
    grasps = _Grasps(ctx, contacts)
    with ctx.stats.timed("reach"):
        check_part_distance(assembly, disassembly_plan, workcell)
        for k, name in enumerate(order):
            command_deadline.check(f"grasps and reach of {k} of {len(order)} parts checked")
            none = grasps.no_grasp_text(name)
            if none is not None:
                raise _OrderFailed(none[0], k, budget=not none[1])
            check_grasp_reach(
                name,
                {a: grasps.candidates(name, a) for a in workcell.arm_names},
                disassembly_plan,
                workcell,
                partial(_staging_problem, ctx, name),
            )

    choices = _Choices()
    history: dict[int, list[str]] = {}
    cache: dict[bytes, PlacementResult | StepFailure] = {}
    moved_cache: dict[bytes, tuple[dict[str, NDArray[np.float64]], PlacementResult]] = {}
    budget = False
    while True:
        try:
            steps, events = _attempt(ctx, grasps, choices, staging, cache, moved_cache)
            break
        except _Failure as f:
            history.setdefault(f.index, []).append(f"arm {f.arm}: {f.cause}")
            budget |= f.budget
            if time.monotonic() > deadline:
                raise timeout_error(config.timeout_s, _failure_text(f, history)) from None
            if not _next_choice(ctx, grasps, choices, f):
                never = grasps.held_in_no_order(f.part)
                if never is not None:
                    # Jaw grasps are a random sample: their end proves nothing. A cup's
                    # points are a grid over every flat face, taken as all there are.
                    sampled = any(
                        isinstance(ctx.workcell.tool_of(a), ParallelJawTool)
                        for a in ctx.workcell.arm_names
                    )
                    raise _refusal(never, sampled) from None
                unproven = budget or choices.passed_over
                raise _OrderFailed(_failure_text(f, history), f.index, unproven) from None
            ctx.stats.restarts += 1
    stats = _stats(ctx, time.perf_counter() - t_start)
    stats["orders_failed"] = float(orders_failed)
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
        tool_length_m=workcell.tool.length_m,
        cup_diameter_m=workcell.tool.cup_diameter_m,
        tools={a: workcell.tool_of(a).to_dict() for a in workcell.arm_names},
    )


def _next_choice(ctx: PlanContext, grasps: _Grasps, choices: _Choices, f: _Failure) -> bool:
    """Have the previous holder regrasp (when it may be what is in the way), else change
    the failing step's grasp, else (early in the order, once) start with the other
    arm, else swap the step's arm; False when all are used up."""
    prev = f.index - 1
    tried = choices.regrasp | choices.regrasped | choices.regrasp_failed
    if prev >= 0 and f.other_arm and prev not in tried:
        choices.regrasp.add(prev)
        return True
    usable = grasps.usable(f.part, f.arm)
    rank = choices.grasp_rank.get(f.part, 0) + 1
    if f.holder is not None and f.other_arm:
        # Grasps whose every insert the holding arm surely blocks where it stands are
        # passed over: trying them would fail the same way.
        while rank < len(usable) and blocked_by(ctx, *f.holder, f.part, f.arm, usable[rank]):
            _LOG.debug("grasp %d of %r passed over: the holding arm blocks it", rank, f.part)
            choices.passed_over = True
            rank += 1
    if rank < len(usable):
        choices.grasp_rank[f.part] = rank
        return True
    # Early in the order, start with the other arm: the alternation stays whole.
    n = len(ctx.plan.assembly_order)
    if not choices.flipped and not choices.swapped and 0 < f.index < max(2, n // 2):
        choices.flipped = True
        choices.arms.clear()
        choices.grasp_rank.clear()
        choices.regrasp.clear()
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


MAX_ORDERS_SHOWN = 3


def _orders_text(failures: list[str]) -> str:
    """The first orders' failures, and how many more failed (each names its step)."""
    shown = "; ".join(failures[:MAX_ORDERS_SHOWN])
    more = len(failures) - MAX_ORDERS_SHOWN
    return shown if more <= 0 else f"{shown}; and {more} more orders failed"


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
        "regrasps": float(s.regrasps),
        "planning_time_s": total_s,
    }
    for phase, n in s.counters.by_phase.items():
        out[f"checks_{phase}"] = float(n)
    for phase, t in s.time_s.items():
        out[f"time_{phase}_s"] = t
    out["pair_tests"] = float(sum(a.pair_tests for a in ctx.arms.values()))
    return out


__all__ = ["plan_two_arm_assembly"]
