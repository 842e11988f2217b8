"""Conservative advancement: the replay's next sample, as late as the clearance allows.

Between two waypoints of the plan each arm's joints move linearly in time, and a
turn of joint k by |Δq_k| moves a point by at most |Δq_k| times its distance from
the joint's axis. That distance is bounded link by link (``_reaches``): the DH
offsets from the joint up the chain, plus how far the link's geoms (on link 6,
the tool, the fingers at full stroke and the held part) reach from the link's
origin. Summed over the waypoints, this bounds how far two bodies can have
moved towards each other since t = 0 (``_bound``): by the joints under each, or,
two links of one arm, by the joints between them alone.

MuJoCo measures the clearance c of every pair within ``margin_m`` (the margin is
put, for one extra collision pass, on the geoms of the arms that move before the
next event, and on what they hold; a pair not reported is at least that far
apart). A pair c apart at t is still more than ``gap_m`` apart up to any t' by
which its bound has grown by c - gap_m; a pair already closer keeps its distance
as long as nothing moves it. So free transit is sampled coarsely, and where
bodies are close (contact, grasp, insertion) the replay steps as a fixed grid
would (``fine_steps``: no joint turns more than ``joint_step_rad`` and no point
moves more than ``motion_step_m``, at most half the thinnest part: joint k moving
a point by at most |Δq_k| times how far the links beyond it reach from its axis,
``levers``). A joint housing, which the next joint only spins in place, counts
against its arm's later links from that joint on (``axial.py``). Every event
(a segment or step boundary, where holds and jaws change at once) is sampled,
and the sample after it is a fine step, since the state at an event may be that
of the motion before it.

The contacts the replay reports come from the pass without the margin, as
before; the margin's pass only says how far the next sample may be.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.part import Part
from furniplan.plan_timeline import PlanTimeline
from furniplan.sim.arms import URGeometry
from furniplan.sim.axial import lifted_links
from furniplan.sim.cell import Cell

MARGIN_M = 0.1  # clearances are measured up to this far apart


def fine_steps(
    timeline: PlanTimeline,
    bps: NDArray[np.float64],
    joint_step_rad: float,
    motion_step_m: float,
    reach_m: float | NDArray[np.float64],
) -> NDArray[np.float64]:
    """(n - 1,) the fine step (s) within each interval of the breakpoints ``bps``: no
    joint turns more than ``joint_step_rad`` and no point within ``reach_m`` of a
    joint's axis moves more than ``motion_step_m`` in one. ``reach_m``: one distance
    for every joint, or (arms, 6, n - 1) one per arm of ``timeline.arms``, joint and
    interval (``Advance.levers``)."""
    n = np.ones(len(bps) - 1)
    levers = np.asarray(reach_m, dtype=float)
    for i, arm in enumerate(timeline.arms):
        q = timeline.q_at(arm, bps)
        dq = np.abs(np.diff(q, axis=0))
        n = np.maximum(n, np.ceil(dq.max(axis=1) / joint_step_rad))
        motion = dq.sum(axis=1) * levers if levers.ndim == 0 else (dq * levers[i].T).sum(axis=1)
        n = np.maximum(n, np.ceil(motion / motion_step_m))
    return np.diff(bps) / n


def motion_reach_m(geometry: URGeometry, parts: list[Part]) -> float:
    """How far from a joint a point of the arm, its tool or a held part may be: one
    ``reach_m`` of ``fine_steps`` for a whole plan (the replay's own are per joint and
    stretch of the plan, ``Advance.levers``)."""
    tool_m = max(
        [geometry.tool_length_m]
        + [float(r.get("length_m", 0.0)) for ts in geometry.tool_sets.values()  # type: ignore[arg-type]
           for r in ts.values()]
    )  # fmt: skip
    part_radius = max(
        [float(np.linalg.norm(p.mesh.vertices, axis=1).max()) + tool_m for p in parts] + [0.0]
    )
    arms = max(
        float(np.sum(np.abs(a)) + np.sum(d))
        for d, a, _ in [geometry.dh(None), *map(geometry.dh, geometry.arm_models)]
    )
    return arms + tool_m + part_radius


class Advance:
    """The sample instants of a replay of ``cell``, each chosen from the one before.

    bps: (n,) the timeline's breakpoints; steps: the fine step's (joint_step_rad,
    motion_step_m) of ``fine_steps``, each joint's reach its own (``levers``); gap_m:
    how close two bodies may come between samples; fixed: sample the fine grid
    everywhere instead (the oracle of tests and the baseline of benchmarks).

    A body is coded as a term 1 + 100 arm + 10 lo + hi: joints lo+1..hi of that arm
    move it (lo 0 but for two links of one arm); 0 for a body nothing moves (the
    floor, a base, a pedestal, a part not held). A pair's key is one term, or two,
    the larger times 1000; a negative key -mask bounds every pair of the arms in
    the bit mask.
    """

    def __init__(
        self,
        cell: Cell,
        geometry: URGeometry,
        bps: NDArray[np.float64],
        steps: tuple[float, float],
        gap_m: float,
        fixed: bool = False,
    ) -> None:
        self.cell, self.bps = cell, bps
        self.gap_m, self.margin_m, self.fixed = gap_m, MARGIN_M, fixed
        tl, ent = cell.timeline, cell.scene.geom_entity
        self.arms = tl.arms
        self.index = {a: i for i, a in enumerate(self.arms)}
        events = {0.0, float(bps[-1])}
        for segs in tl.segments.values():
            events.update(t for s in segs for t in (s.start_s, s.end_s))
        events.update(t for st in tl.plan.steps for t in (st.start_s, st.end_s))
        self.events = np.array(sorted(events))
        self.event_set = set(self.events.tolist())
        # Per geom: its arm (-1: none), its link (the tool's is 6) and its term.
        link = np.array([min(max(e.link or 0, 0), 6) if e.kind == "arm" else 0 for e in ent])
        arm = np.array([self.index.get(e.arm or "", -1) for e in ent])
        self.geom_arm = np.where(link > 0, arm, -1)
        self.geom_link = link
        self.geom_term = np.where(self.geom_arm >= 0, 1 + 100 * self.geom_arm + link, 0)
        # Against later links of its arm, a joint housing counts from the next link.
        lifted = lifted_links(cell.scene.model, np.where(self.geom_arm >= 0, link, 0))
        self.lift_list = np.where(self.geom_arm >= 0, 1 + 100 * self.geom_arm + lifted, 0).tolist()
        self.part_geoms = {p.name: [g for g, e in enumerate(ent) if e.part == p.name]
                           for p in cell.parts}  # fmt: skip
        # Per arm (each of its own model): joint 1's origin to link l's, along the chain.
        self.chain = np.array([_chain(geometry.dh(a)) for a in self.arms]).reshape(-1, 7)
        self.R, self.moved = self._reaches(bps)
        self.fine = fine = fine_steps(tl, bps, *steps, self.levers())
        self._G: dict[int, NDArray[np.float64]] = {}
        self._lists: dict[int, list[float]] = {}
        self._by_holding: dict[tuple[tuple[str, str], ...], _Posed] = {}
        self.bps_list, self.fine_list = bps.tolist(), fine.tolist()
        self.event_list = self.events.tolist()
        self.arm_list, self.term_list = self.geom_arm.tolist(), self.geom_term.tolist()
        n = len(self.arms)
        self.whole = [self._list(-(1 << a)) for a in range(n)]
        self.all_key = -((1 << n) - 1)
        # A pair with a body of arm a, unseen, is bounded with each other arm's motion.
        self.unseen = [[-((1 << a) | (1 << b)) for b in range(n) if b != a] or [-(1 << a)]
                       for a in range(n)]  # fmt: skip

    def _reaches(self, bps: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """R[a, l, j]: how far a point of arm a's link l (of link 6: of the tool, the
        fingers and the held part) lies at most from joint 1's origin along the chain,
        in interval j of the breakpoints: ``chain[l]`` (joint 1's origin to link l's)
        plus its reach from link l's origin. moved[a, k, j]: |Δq| of joint k + 1."""
        cell, tl, m = self.cell, self.cell.timeline, self.cell.scene.model
        reach = np.linalg.norm(m.geom_pos, axis=1) + m.geom_rbound  # from the geom's body
        mid = 0.5 * (bps[:-1] + bps[1:])
        R = np.zeros((len(self.arms), 7, len(mid)))
        moved = np.zeros((len(self.arms), 6, len(mid)))
        for i, arm in enumerate(self.arms):
            stroke = max(float(r.get("stroke_m", 0.0))  # type: ignore[arg-type]
                         for r in cell.tool_sets.get(arm, {}).values() or [{}])  # fmt: skip
            for link in range(1, 7):
                mine = (self.geom_arm == i) & (self.geom_link == link)
                ext = float(reach[mine].max()) if mine.any() else 0.0
                R[i, link] = self.chain[i, link] + ext + (0.5 * stroke if link == 6 else 0.0)
            sites = cell.scene.tool_sites.get(arm, {}).values() or [cell.scene.tcp_site[arm]]
            tcp = max(float(np.linalg.norm(m.site_pos[s])) for s in sites)
            for k, h in enumerate(tl.holds):
                if h.arm == arm:  # the part, from link 6's origin through the grasp
                    g = self.part_geoms[h.part]
                    part = float(reach[g].max()) if len(g) else 0.0
                    out = tcp + float(np.linalg.norm(cell.grasps[k][:3, 3])) + part
                    held = (mid >= h.start_s) & (mid <= h.end_s)
                    R[i, 6, held] = np.maximum(R[i, 6, held], self.chain[i, 6] + out)
            q = tl.q_at(arm, bps)
            moved[i] = np.abs(np.diff(q, axis=0)).T
        return R, moved

    def levers(self) -> NDArray[np.float64]:
        """(arms, 6, n - 1) how far from joint k's axis a point it turns (of links k to 6,
        the tool, its fingers and a held part) lies at most, per interval: from joint 1's
        origin along the chain to it, less to link k's origin, where the axis passes."""
        far = np.maximum.accumulate(self.R[:, :0:-1], axis=1)[:, ::-1]  # links k..6
        return np.maximum(far - self.chain[:, 1:, None], 0.0)

    def _bound(self, key: int) -> NDArray[np.float64]:
        """(n,) at the breakpoints, from t = 0: how far the two bodies of a pair of
        ``key`` can have moved towards each other."""
        if key in self._G:
            return self._G[key]
        rate = np.zeros(len(self.bps) - 1)
        if key < 0:  # any pair of these arms' bodies: their farthest point, every joint
            for a in range(len(self.arms)):
                if -key >> a & 1:
                    rate += self.R[a].max(axis=0) * self.moved[a].sum(axis=0)
        for term in (key // 1000, key % 1000) if key > 0 else ():
            if term:
                a, lo, hi = (term - 1) // 100, (term - 1) // 10 % 10, (term - 1) % 10
                # Joint k's axis passes link k's origin, chain[k] along from joint 1's.
                arm = self.R[a, hi][None, :] - self.chain[a, lo + 1 : hi + 1, None]
                rate += (arm * self.moved[a, lo:hi]).sum(axis=0)
        self._G[key] = G = np.concatenate([[0.0], np.cumsum(rate)])
        return G

    def next_time(self, t: float, holders: dict[str, str]) -> float | None:
        """The sample after ``t`` (the cell posed there, ``holders`` as
        ``Cell.set_time`` gave them), or None at the end."""
        bps = self.bps_list
        if t >= bps[-1]:
            return None
        j = min(bisect.bisect_right(bps, t) - 1, len(self.fine_list) - 1)
        h, end = self.fine_list[j], bps[j + 1]
        fine = end if t + 1.001 * h >= end else t + h  # no sliver before a breakpoint
        event = self.event_list[bisect.bisect_right(self.event_list, t)]
        if self.fixed or t in self.event_set:
            return min(fine, event)
        return min(event, max(fine, self._advance(t, j, event, fine, holders)))

    def _advance(
        self, t: float, j: int, event: float, fine: float, holders: dict[str, str]
    ) -> float:
        """The latest t' up to which the clearances at t (in interval j of the
        breakpoints) prove every pair more than ``gap_m`` apart, or as far apart as
        at t; no later than the next event, at ``event``; ``fine`` when it cannot
        be later than that."""
        bps = self.bps_list
        w = (t - bps[j]) / (bps[j + 1] - bps[j])
        e = bisect.bisect_left(bps, event)
        moving = [a for a, G in enumerate(self.whole) if G[e] > G[j] + w * (G[j + 1] - G[j])]
        if not moving:
            return event
        posed = self._posed(holders)
        # The contacts the replay found here (none apart) and the bound of all the arms
        # over the margin may leave no room beyond the fine step: then no margin pass.
        budget = {k: self.margin_m for a in moving for k in self.unseen[a]}
        self._closest(posed.keys, budget)
        if self._soonest(budget, j, w) <= fine:
            return fine
        # The margin on what moves before the event: a pair of bodies at rest keeps
        # its distance.
        m, d = self.cell.scene.model, self.cell.scene.data
        which = tuple(moving)
        if which not in posed.margins:
            takes = np.zeros(len(self.arms) + 1)  # by arm + 1, 0 for none
            takes[np.array(moving) + 1] = self.margin_m
            posed.margins[which] = takes[posed.arm_1]
        m.geom_margin[:] = posed.margins[which]
        mujoco.mj_collision(m, d)
        m.geom_margin[:] = 0.0
        self._closest(posed.keys, budget)
        return self._soonest(budget, j, w)

    def _posed(self, holders: dict[str, str]) -> _Posed:
        """The geoms' arms and the pairs' keys with the parts held by ``holders``
        (each rigid on its holder's link 6, as the tool is), made once per holding."""
        which = tuple(sorted(holders.items()))
        if which not in self._by_holding:
            arm, term, lift = list(self.arm_list), list(self.term_list), list(self.lift_list)
            for part, holder in holders.items():
                a = self.index[holder]
                for g in self.part_geoms[part]:
                    arm[g], term[g] = a, 1 + 100 * a + 6
                    lift[g] = term[g]
            keys = _pair_keys(arm, term, lift)
            self._by_holding[which] = _Posed(np.array(arm) + 1, keys, {})
        return self._by_holding[which]

    def _closest(self, keys: NDArray[np.int64], budget: dict[int, float]) -> None:
        """Lower ``budget`` (key → metres) to the closest of the contacts MuJoCo found,
        ``keys`` (ngeom, ngeom) the pairs' keys as posed (``_pair_keys``; 0: no key)."""
        d = self.cell.scene.data
        n = d.ncon
        if not n:
            return
        contact = d.contact
        geom = contact.geom[:n]
        found = keys[geom[:, 0], geom[:, 1]].tolist()
        inf, get = math.inf, budget.get
        for k, c in zip(found, contact.dist[:n].tolist(), strict=True):
            if k and c < get(k, inf):
                budget[k] = c

    def _soonest(self, budget: dict[int, float], j: int, w: float) -> float:
        """The soonest instant a pair of a key, ``budget`` apart (less ``gap_m``), may
        be closer, from a fraction w into interval j. Every pair moves no faster than
        the bound of all the arms: the keys are taken in the order of the instant
        that bound gives them, each one's own until the next could not be sooner."""
        gap, every, bps = self.gap_m, self._list(self.all_key), self.bps_list
        # ``_reach(every, j, w, room)`` of each key, inline: it runs per key and sample.
        base, last = every[j] + w * (every[j + 1] - every[j]), len(every)
        order = []
        for k, c in budget.items():
            room = max(c - gap, 0.0)
            y = base + room
            i = bisect.bisect_right(every, y)
            if i >= last:
                order.append((math.inf, k, room))
            else:
                lo, hi = every[i - 1], every[i]
                order.append((bps[i - 1] + (y - lo) / (hi - lo) * (bps[i] - bps[i - 1]), k, room))
        order.sort()
        best = math.inf
        for soonest, k, room in order:
            if soonest >= best:
                break
            best = min(best, self._reach(self._list(k), j, w, room))
        return best

    def _list(self, key: int) -> list[float]:
        """``_bound(key)`` as a list, for bisection."""
        if key not in self._lists:
            self._lists[key] = self._bound(key).tolist()
        return self._lists[key]

    def _reach(self, G: list[float], j: int, w: float, budget: float) -> float:
        """When G (non-decreasing on ``bps``) has grown by ``budget`` since the instant
        a fraction w into interval j (inf: never); for a ``budget`` of 0, the last
        instant it has not grown at all."""
        y = G[j] + w * (G[j + 1] - G[j]) + budget
        i = bisect.bisect_right(G, y)
        if i >= len(G):
            return math.inf
        bps = self.bps_list
        return bps[i - 1] + (y - G[i - 1]) / (G[i] - G[i - 1]) * (bps[i] - bps[i - 1])


class _Posed(NamedTuple):
    """The geoms as one holding poses them: ``arm_1`` (ngeom,) each geom's arm + 1 (0:
    none); ``keys`` (ngeom, ngeom) each pair's key (``_pair_keys``); ``margins``: the
    geoms' margins for the arms that move (their indices) as they are met."""

    arm_1: NDArray[np.int64]
    keys: NDArray[np.int64]
    margins: dict[tuple[int, ...], NDArray[np.float64]]


def _pair_keys(arm: list[int], term: list[int], lift: list[int]) -> NDArray[np.int64]:
    """(ngeom, ngeom) the key of each pair of geoms (``Advance``), ``arm`` and ``term``
    of each geom as posed (a held part's its holder's); 0 for a pair that needs none.

    Two links of one arm are moved by the joints between them alone (none when rigid
    on one link), from the lower one's ``lift`` (its term, or the next link's for a
    joint housing, ``axial.py``); else the key is the two terms, the larger times 1000
    (none for two bodies at rest)."""
    a, t = np.array(arm, dtype=np.int64), np.array(term, dtype=np.int64)
    up = np.array(lift, dtype=np.int64)
    t1, t2 = t[:, None], t[None, :]
    hi, lo = np.maximum(t1, t2), np.minimum(t1, t2)
    lo_up = np.where(t1 <= t2, up[:, None], up[None, :])  # the lower one's, lifted
    one_arm = (lo != 0) & (a[:, None] == a[None, :])
    keys = np.where(one_arm, hi + 10 * ((lo_up - 1) % 100), hi * 1000 + lo)
    keys[one_arm & (hi <= lo_up)] = 0
    return keys


def _chain(dh: tuple[tuple[float, ...], ...]) -> NDArray[np.float64]:
    """(7,) how far link l's origin lies at most from joint 1's, along the chain of a
    model's DH parameters ``dh`` (d, a, alpha)."""
    d, a = dh[0], dh[1]
    return np.concatenate([[0.0, 0.0], np.cumsum([math.hypot(a[j], d[j]) for j in range(5)])])
