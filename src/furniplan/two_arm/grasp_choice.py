"""Grasp choice: the grasps of each part ranked per arm, and those the arm can use.

Each arm grasps with its own tool. A part's grasps are its tool's candidates free
of the parts placed before (those also free of the next part score higher); per
arm they are ranked by the grasp score plus preferences (weights ``W_*``): the
tool axis pointing away from the arm's base and down, the grip high on the part
and near the arm's base. The usable ones are those the arm holds free of the
floor, itself and the placed parts, reachable all along the finishing path.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan.grasps.grasp import Grasp
from furniplan.grasps.grasp_options import CupSpots, GraspOptions
from furniplan.grasps.tool_grasps import friction_of, no_tool_grasp_proof, tool_grasps
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_staging import staging_problem, waits_in_rack
from furniplan.two_arm.cup_hold import final_load
from furniplan.two_arm.grasp_drops import ArmAtPart, Drops, drop_cause
from furniplan.two_arm.payload import over_payload, part_mass_kg
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.regrasp import ALL_POINTS, spread_points

_GRASPS_PER_ARM = 4
_POINTS_PER_FACE = 24
# Preferences added to the grasp score when ranking grasps for one arm.
W_AWAY = 0.5
W_DOWN = 0.25
W_KEEP_CLEAR = 1.0
W_HIGH = 0.6
W_NEAR = 0.5


class GraspChoice:
    """Ranked grasps per part and tool, and per (part, arm) those reachable along the
    finishing path. Each arm grasps with its own tool."""

    def __init__(self, motion: ArmMotion, memo: dict[bytes, bool] | None = None) -> None:
        """``memo``: where the test of a grasp held among parts keeps its answers, to
        share them with the grasp choices of other orders of the same plan."""
        self.motion = motion
        self.memo = memo
        self.problem = motion.problem
        self.contacts = motion.problem.contacts
        self.all: dict[tuple[str, str], tuple[Grasp, ...]] = {}
        self._scores: dict[tuple[str, str], tuple[float, ...]] = {}
        self._usable: dict[tuple[str, str], list[Grasp]] = {}
        self.drops: dict[tuple[str, str], Drops] = {}
        self.why_none: dict[tuple[str, str], str] = {}
        # Whether that reason is a fact of the part and tool, not the end of a sample.
        self.none_proven: dict[tuple[str, str], bool] = {}

    def _find(self, name: str, present: tuple[str, ...], arm: str) -> tuple:
        config = self.problem.config
        options = GraspOptions(config.seed, CupSpots(ALL_POINTS), friction_of(config))
        return tool_grasps(
            self.problem.workcell.tool_of(arm),
            self.problem.assembly.part(name),
            self.problem.assembly,
            present,
            options,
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
        key = (name, self.problem.workcell.tool_of(arm).spec)
        if key not in self.all:
            problem = self.problem
            order = problem.order
            k = order.index(name)
            present = tuple(order[:k])
            cands = self._spread(name, present, arm)
            if not cands:
                self.why_none[key], self.none_proven[key] = no_tool_grasp_proof(
                    problem.workcell.tool_of(arm),
                    problem.assembly.part(name),
                    problem.assembly,
                    self.contacts,
                    present=present,
                    friction=friction_of(problem.config),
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
        for arm in self.problem.workcell.arm_names:
            if self.candidates(name, arm):
                return None
            key = (name, self.problem.workcell.tool_of(arm).spec)
            whys.append(self.why_none[key])
            proven &= self.none_proven[key]
        return f"no grasp for part {name!r}: " + "; ".join(dict.fromkeys(whys)), proven

    def for_arm(self, name: str, arm: str) -> list[Grasp]:
        """The part's grasps, best first for ``arm``: the grasp score plus a preference
        for a tool axis pointing away from the arm's base (the arm reaches over the
        part rather than folding back on itself) and down."""
        grasps = self.candidates(name, arm)
        scores = self._scores[(name, self.problem.workcell.tool_of(arm).spec)]
        T_final = self.problem.sequence.finishing_path(name)[-1]
        base = self.problem.workcell.mount(arm).T_world_base[:3, 3]
        centre = T_final[:3, :3] @ self.problem.shapes[name].centre + T_final[:3, 3]
        away = centre[:2] - base[:2]
        away /= max(float(np.linalg.norm(away)), 1e-9)
        bounds = self.problem.assembly.part(name).bounds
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
            problem = self.problem
            wc = problem.workcell
            mass = part_mass_kg(problem.assembly.part(name), problem.config)
            heavy = over_payload(wc, arm, wc.tool_of(arm), mass)
            if heavy:
                self.drops[key] = Drops()
                self.drops[key].causes[("payload", heavy)] += 1
                self._usable[key] = []
                return []
            order = problem.order
            k = order.index(name)
            placed = [(n, problem.shapes[n].model, problem.final_pose(n)) for n in order[:k]]
            # While the arm holds this part, the next one comes home along its path.
            hold_meshes = [(geom, T) for _, geom, T in placed]
            hold_names = [n for n, _, _ in placed]
            if k + 1 < len(order):
                nxt = order[k + 1]
                nxt_path = problem.sequence.finishing_path(nxt)
                idx = np.unique(np.linspace(0, len(nxt_path) - 1, 12).round().astype(int))
                hold_meshes += [(problem.shapes[nxt].model, nxt_path[i]) for i in idx]
                hold_names += [nxt] * len(idx)
            path = problem.sequence.finishing_path(name)
            poses = path[np.unique(np.linspace(0, len(path) - 1, 5).round().astype(int))]
            check = self._arm_at_part(name, arm, poses, placed)
            drops = self.drops[key] = Drops()
            # Grasps that also leave the next part's way free come first; the others
            # need the holding arm to regrasp before the next placement.
            good: list[Grasp] = []
            fallback: list[Grasp] = []
            # A grasp with which the part would wait in a rack comes last: a rack only
            # where the floor will not do.
            racked: list[Grasp] = []
            for g in self.for_arm(name, arm):
                if len(good) >= _GRASPS_PER_ARM:
                    break
                command_deadline.check(
                    f"grasps of {name!r} for arm {arm!r}: {sum(drops.causes.values())} dropped, "
                    f"{len(good) + len(fallback)} usable"
                )
                if _cup_slips(problem, arm, name, g, drops) or drop_cause(check, g, drops):
                    continue
                if waits_in_rack(problem, name, arm, g):
                    if len(racked) < _GRASPS_PER_ARM:
                        racked.append(g)
                    continue
                if check.free_at(path[-1], g, hold_meshes, hold_names):
                    good.append(g)
                elif len(fallback) < _GRASPS_PER_ARM:
                    fallback.append(g)
            self._usable[key] = (good + fallback + racked)[:_GRASPS_PER_ARM]
        return self._usable[key]

    def _arm_at_part(
        self, name: str, arm: str, poses: NDArray[np.float64], placed: list
    ) -> ArmAtPart:
        problem, wc = self.problem, self.problem.workcell
        return ArmAtPart(
            kin=problem.kin[arm],
            coll=self.motion.arms[arm],
            poses=poses,
            placed=placed,
            carried=problem.shapes[name].model,
            staging_problem=partial(staging_problem, problem, name, arm),
            floor_z=wc.floor_z,
            shoulder=wc.shoulder_centre(arm),
            tool_length_m=wc.tool_of(arm).length_m,
            coll_for_grip=partial(self.motion.arm_model, arm),
            memo=self.memo,
            key=repr((name, wc.tool_of(arm).spec, problem.kin[arm].model)).encode()
            + problem.kin[arm].T_world_base.tobytes()
            + problem.kin[arm].T_flange_tcp.tobytes(),
        )

    def held_in_no_order(self, name: str) -> str | None:
        """Why no arm can hold part ``name`` at its final pose whatever the order, or
        None: every grasp sampled on its faces with nothing else placed (when the most
        faces are exposed) is out of reach there, puts the arm into the floor or
        itself, or leaves the part nowhere to wait. None of that depends on the order."""
        final = self.problem.sequence.finishing_path(name)[-1:]
        texts = {}
        for arm in self.problem.workcell.arm_names:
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

    def cup_dropped(self, name: str, arm: str) -> bool:
        """Whether the cup's pull removed some of ``usable(name, arm)``'s grasps."""
        self.usable(name, arm)
        return bool(self.drops[(name, arm)].cup_need_n)

    def none_usable(self, name: str, arm: str) -> str:
        """Why ``usable(name, arm)`` is empty, with numbers."""
        if not self.candidates(name, arm):
            tool = self.problem.workcell.tool_of(arm)
            return f"arm {arm}'s {tool.label}: {self.why_none[(name, tool.spec)]}"
        self.usable(name, arm)
        return self.drops[(name, arm)].text(name, f"arm {arm}")


def _cup_slips(problem: Problem, arm: str, name: str, grasp: Grasp, drops: Drops) -> bool:
    """Whether ``arm``'s cup would let the part go at its final pose under the insertion
    push (counted in ``drops``); False for jaws."""
    load = final_load(problem, arm, name, grasp)
    if load is None or load.ratio <= 1.0:
        return False
    tool = problem.workcell.tool_of(arm)
    drops.cup_need_n.append(load.need_n)
    drops.causes[("cup", f"the {tool.label}'s {load.pull_n:.0f} N")] += 1
    return True
