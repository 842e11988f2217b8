"""The pose-free half of the jaw grasp search: the grasp frames that hold a part
by its own shape and weight alone, whatever its pose and the other parts.

Pairs are tried in rounds (``spread`` over their families, best lever first).
Each pair's frames are kept when the pads' faces meet the part, the fingers and
palm are free of the part with the jaws open and closed (``SelfClearance``), and
the weight's torque is held; frames whose palm or fingers would enter the part
are slid towards the edge behind the pads (``edge_shift``), and each working
frame is also drawn back so the fingertips stop short of the far side
(``tip_shift``). Every frame kept is then checked on the pads' contact patch
(``pad_patches``): the faces the pads bear on where they close, and the
friction and torsion on that patch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.part import Part
from furniplan.grasps.grasp_options import GraspOptions
from furniplan.grasps.jaws.clearance import SelfClearance
from furniplan.grasps.jaws.contact import (
    PadPatches,
    pad_cover,
    pad_patches,
    torsion_lever,
)
from furniplan.grasps.jaws.friction import holds, slant_grip_n, torque_limit, weight_n
from furniplan.grasps.jaws.pads import PAD_POINTS
from furniplan.grasps.jaws.pairs import Pairs, antipodal_pairs, frames_about, spread
from furniplan.grasps.jaws.rays import first_hits
from furniplan.grasps.jaws.slides import edge_shift, tip_shift
from furniplan.grasps.jaws.vec3 import cross3
from furniplan.robot.tool import ParallelJawTool

MIN_WIDTH_M = 0.001  # sheet steel (1.5 mm walls) is gripped by its edge; slivers are not
ROUNDS = 3  # rounds of ``max_pairs`` pairs tried while grasps work on too few pairs
MAX_ROUNDS = 8  # and while every grasp found is blocked where the part is held
ENOUGH_PAIRS = 6  # grasp centres that end the rounds

Frame = tuple[NDArray[np.float64], float, float, float]  # (T_part_tcp, width, lever, cover)
_Kept = tuple[int, NDArray[np.float64], float, float, float]  # a pair's index, then a Frame


@dataclass
class SearchWork:
    """Grasp frames the jaw search has tried, on the part alone or in place, in this
    process: work a planner's budget counts beside its validity checks
    (``PlanStats.work``), as it takes as much of the planner's time."""

    tested: int = 0


WORK = SearchWork()


@dataclass
class JawReport:
    """What the search found, for explanations (widths in metres)."""

    pairs: int = 0
    narrowest_m: float = np.inf
    fitting: int = 0
    friction: list[str] = field(default_factory=list)
    blockers: set[str] = field(default_factory=set)
    tried: int = 0
    torque_only: bool = False  # friction fails only by the torque at the levers sampled
    slid: int = 0  # grasps slid to an edge (``edge_shift``)
    turned: int = 0  # of those, how many the weight turns in the pads
    collided: int = 0  # grasps whose fingers or palm meet the part itself
    # Grasps free of the part whose pads hold it nowhere, by ``PadPatches.why`` (and
    # "torsion"), and the least slant of the faces under the pads among them (degrees).
    pads: dict[str, int] = field(default_factory=dict)
    slant_deg: float = np.inf


@dataclass(frozen=True)
class Intrinsic:
    """What the search finds from the part's own shape and weight alone, whatever
    its pose and the other parts: the report so far, and the frames that keep
    clear of the part itself, with their widths, lever arms and pad cover."""

    mesh: trimesh.Trimesh  # kept so the cache key (its id) stays this mesh's
    rep: JawReport
    frames: tuple[Frame, ...]
    # Another round of pairs: the same, with the frames of that round added (None when
    # every round has been tried or no pair is left).
    resume: Callable[[], Intrinsic | None] | None = None


def intrinsic_grasps(part: Part, tool: ParallelJawTool, options: GraspOptions) -> Intrinsic:
    """The frames that hold ``part`` alone (see ``Intrinsic``), after the first rounds."""
    rep = JawReport()
    sampling = options.jaws
    p, q, width = antipodal_pairs(part.mesh, sampling.samples, options.seed, sampling.normal_cos)
    rep.pairs = len(width)
    # Thinner than a grip can be is no width to grip (a sliver, coincident faces).
    thick = width >= MIN_WIDTH_M
    rep.narrowest_m = float(width[thick].min()) if thick.any() else np.inf
    fit = thick & (width <= tool.max_width_m)
    p, q, width = p[fit], q[fit], width[fit]
    rep.fitting = len(width)
    if not len(width):
        return Intrinsic(part.mesh, rep, ())
    search = _PairRounds(part, tool, options, rep, (p, q, width))
    # Pairs in rounds, each spread over the families of pairs not tried yet, until
    # grasps on enough pairs work: a part whose many slanted faces (a funnel, a
    # bent sheet) make many small families is tried beyond their first pairs. Later
    # rounds, up to ``MAX_ROUNDS``, are left for when every grasp found is blocked
    # where the part must be held (``Intrinsic.resume``).
    rounds, more = 0, True
    while rounds < ROUNDS and more and len(search.working) < ENOUGH_PAIRS:
        more = search.one_round()
        rounds += 1
    return search.snapshot(rounds, more and bool(search.left))


def grasp_axes(
    mesh: trimesh.Trimesh,
    p: NDArray[np.float64],
    q: NDArray[np.float64],
    width: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(n, 3) the grasp axis of each pair ``p`` → ``q`` (n, 3), ``width`` (n,) apart:
    the bisector of its two faces' normals. Parallel pads pressed on faces not
    quite opposite (a taper, facets of a round part) each tilt against their face
    by half the angle between them, the least misfit the pads must conform to
    (``pads.py``); on opposite faces it is the line between the points."""
    d = (q - p) / width[:, None]
    n = len(d)
    step = 5e-5  # each face found by a ray from just outside it, along the pair
    origins = np.vstack([p - step * d, q + step * d])
    hit, ray, tri = first_hits(mesh, origins, np.vstack([d, -d]), max_ahead=4.0 * step)
    normal = np.full((2 * n, 3), np.nan)
    near = np.linalg.norm(hit - origins[ray], axis=1) <= 2.0 * step
    normal[ray[near]] = mesh.face_normals[tri[near]]
    b = normal[n:] - normal[:n]  # q's outward normal minus p's
    b /= np.maximum(np.linalg.norm(b, axis=1, keepdims=True), 1e-12)
    good = np.isfinite(b).all(axis=1) & (np.einsum("ij,ij->i", b, d) > 0.5)
    return np.where(good[:, None], b, d)


class _PairRounds:
    """The pairs of one part in rounds: which are left, which were tried, the
    frames kept so far and the pairs they hold on."""

    def __init__(
        self,
        part: Part,
        tool: ParallelJawTool,
        options: GraspOptions,
        rep: JawReport,
        pairs: Pairs,
    ) -> None:
        p, q, width = pairs
        friction = options.friction
        self.part, self.mesh, self.tool, self.friction = part, part.mesh, tool, friction
        self.angles, self.max_pairs = options.jaws.angles, options.jaws.max_pairs
        self.rep = rep
        self.width = width
        self.axis = grasp_axes(self.mesh, p, q, width)
        self.centre = 0.5 * (p + q)
        # Distance of the centroid (the part frame's origin) from each grasp axis.
        lever = np.linalg.norm(cross3(-self.centre, self.axis), axis=1)
        held, torque_only = holds(part, tool, friction, lever, rep.friction)
        rep.torque_only = rep.torque_only or torque_only
        self.left = [i for i in np.argsort(lever, kind="stable") if held[i]]
        self.tried: list[int] = []
        self.checker = SelfClearance(part)
        self.torque_ok = torque_limit(part, tool, friction)
        self.weight = weight_n(part, friction)
        self.kept: list[Frame] = []
        self.working: set[int] = set()  # the pairs with a grasp that works

    def one_round(self) -> bool:
        """Tries the next round of pairs; False when no pair is left."""
        picked = spread((self.centre, self.axis, self.width), self.left,
                        0.5 * self.tool.pad_width_m, self.max_pairs,
                        self.tried if self.tried else None)  # fmt: skip
        if not picked:
            return False
        taken = set(picked)
        self.left = [i for i in self.left if i not in taken]
        self.tried = self.tried + picked
        found = self.grasps_of(picked)
        self.kept.extend(k[1:] for k in found)
        self.working.update(k[0] for k in found)
        return True

    def snapshot(self, rounds: int, more: bool) -> Intrinsic:
        """The frames kept so far, resumable for another round while any is left."""

        def resume() -> Intrinsic | None:
            return self.snapshot(rounds + 1, self.one_round()) if rounds < MAX_ROUNDS else None

        return Intrinsic(self.mesh, self.rep, tuple(self.kept), resume if more else None)

    def attempt(
        self, T: NDArray[np.float64], w: float, ax: NDArray[np.float64], cover: float,
        torque: bool = True,
    ) -> str:  # fmt: skip
        """What keeps one grasp frame from working on the part alone ("" if nothing)."""
        self.rep.tried += 1
        WORK.tested += 1
        deadline.check(f"antipodal grasps of {self.part.name!r}: {self.rep.tried} tried")
        if torque and not self.torque_ok(float(np.linalg.norm(cross3(-T[:3, 3], ax)))):
            return "friction"
        if cover <= 0.0:
            return "empty space beside the part (the pads miss it)"
        if self.checker.collides(self.tool, T, w):
            self.rep.collided += 1
            return "the part itself"
        return ""

    def grasps_of(self, picked: list[int]) -> list[_Kept]:
        """The frames of the pairs ``picked`` that work on the part alone, each with
        its pair's index, width, lever arm and pad cover."""
        which = [i for i in picked for _ in range(self.angles)]
        frames = [T for i in picked for T in frames_about(self.centre[i], self.axis[i],
                                                          self.angles)]  # fmt: skip
        widths = self.width[which]
        # Every frame of every pair picked, its pads' cover cast in one batch of rays.
        covers = list(pad_cover(self.mesh, self.tool, np.array(frames), widths))
        results = [self.attempt(T, float(widths[k]), self.axis[which[k]], float(covers[k]))
                   for k, T in enumerate(frames)]  # fmt: skip
        self._slide_to_edges(which, frames, widths, covers, results)
        kept: list[_Kept] = []
        for k, why in enumerate(results):
            if why:
                if why != "friction":
                    self.rep.blockers.add(why)
                continue
            lev = float(np.linalg.norm(cross3(-frames[k][:3, 3], self.axis[which[k]])))
            kept.append((which[k], frames[k], float(widths[k]), lev, float(covers[k])))
        good = [k for k, why in enumerate(results) if not why]
        kept += self._drawn_back(which, [frames[k] for k in good], good, widths)
        return self._on_patches(kept)

    def _slide_to_edges(
        self,
        which: list[int],
        frames: list[NDArray[np.float64]],
        widths: NDArray[np.float64],
        covers: list[float],
        results: list[str],
    ) -> None:
        """Where the palm or fingers would enter the part (a panel gripped far from its
        edge), the grasp slid towards the edge behind the pads: ``frames``, ``covers``
        and ``results`` updated in place."""
        inner = [k for k, why in enumerate(results) if why == "the part itself"]
        slid = edge_shift(self.mesh, self.tool,
                          np.array([frames[k] for k in inner]).reshape(-1, 4, 4),
                          widths[inner])  # fmt: skip
        moved = [(k, T) for k, T in zip(inner, slid, strict=True) if T is not None]
        slid_cover = pad_cover(self.mesh, self.tool,
                               np.array([T for _, T in moved]).reshape(-1, 4, 4),
                               widths[[k for k, _ in moved]])  # fmt: skip
        for (k, T), cover in zip(moved, slid_cover, strict=True):
            self.rep.slid += 1
            results[k] = self.attempt(T, float(widths[k]), self.axis[which[k]], float(cover))
            self.rep.turned += results[k] == "friction"
            frames[k], covers[k] = T, float(cover)

    def _drawn_back(
        self,
        which: list[int],
        working: list[NDArray[np.float64]],
        good: list[int],
        widths: NDArray[np.float64],
    ) -> list[_Kept]:
        """Each working grasp whose fingertips reach past the part's far side, also
        drawn back: lying on that side, the part is picked with the fingers above the
        floor. A part thinner than the pads is then held by the pads' tips alone (the
        TCP, at the pads' centre, beyond the part), over ``MIN_OVERLAP_M`` at least."""
        shallow = tip_shift(self.mesh, self.tool, np.array(working).reshape(-1, 4, 4),
                            widths[good])  # fmt: skip
        drawn = [(k, T) for k, T in zip(good, shallow, strict=True) if T is not None]
        # The torque is checked on the pads' contact patch (``_on_patches``).
        drawn = [
            (k, T)
            for k, T in drawn
            if not self.attempt(T, float(widths[k]), self.axis[which[k]], 1.0, torque=False)
        ]
        drawn_T = np.array([T for _, T in drawn]).reshape(-1, 4, 4)
        drawn_cover = pad_cover(self.mesh, self.tool, drawn_T, widths[[k for k, _ in drawn]])
        out: list[_Kept] = []
        for (k, T), cover in zip(drawn, drawn_cover, strict=True):
            lev = float(np.linalg.norm(cross3(-T[:3, 3], self.axis[which[k]])))
            out.append((which[k], T, float(widths[k]), lev, float(cover)))
        return out

    def _on_patches(self, kept: list[_Kept]) -> list[_Kept]:
        """Those of ``kept`` whose pads hold the part where they close on it.

        Each pad closes from the jaws' opening along the grasp axis at every point of
        its face: where it first meets the part it must bear on faces it conforms to
        (``pads.py``, which the simulator's pick check shares), over a patch
        ``MIN_OVERLAP_M`` long at least (or a line across the pads on a rod or
        tube), and the friction of that patch, less what the faces' slant takes,
        must hold the weight, the push and the weight's torque (``torsion_lever``).
        A contact narrower than the grid's rows (a thin rod's facet) can lie between
        two rows at the pair's centre: a grasp that fails where the pads met a surface
        curving away is tried again shifted half a row along the fingers, which puts
        a row on that line (the simulator's pick check closes the pads on the same
        grid)."""
        if not kept:
            return kept
        out: list[_Kept] = []
        res = self._patch_holds(kept)
        failed = [k for k, ok in zip(kept, res.ok, strict=True) if not ok]
        # Only where the pads met a surface curving away: a narrow contact line.
        curved = [c for c, ok in zip(res.curved, res.ok, strict=True) if not ok]
        out += [(k[0], k[1], k[2], float(lp), k[4])
                for k, ok, lp in zip(kept, res.ok, self._levers(kept, res), strict=True)
                if ok]  # fmt: skip
        half_row = 0.5 * self.tool.pad_length_m / PAD_POINTS[1]
        shifted = self._shifted([k for k, c in zip(failed, curved, strict=True) if c], half_row)
        index = [j for j, c in enumerate(curved) if c]
        # Why each failed grasp fails: its shifted frame's reason where that was tried.
        why = [(w, d) for w, d, ok in zip(res.why, res.slant_deg, res.ok, strict=True) if not ok]
        if shifted:
            res2 = self._patch_holds([k for _, k in shifted])
            levers = self._levers([k for _, k in shifted], res2)
            for (j, k), ok, lp, w, d in zip(shifted, res2.ok, levers, res2.why, res2.slant_deg,
                                            strict=True):  # fmt: skip
                why[index[j]] = (w, float(d))
                if ok:
                    out.append((k[0], k[1], k[2], float(lp), k[4]))
        self._count_refusals([wd for wd in why if wd[0]])
        return out

    def _shifted(self, kept: list[_Kept], step: float) -> list[tuple[int, _Kept]]:
        """Each of ``kept`` moved ``step`` along its approach (TCP z), where the jaws
        still keep clear of the part itself, with its index in ``kept``."""
        Ts = np.array([k[1] for k in kept]).reshape(-1, 4, 4).copy()
        Ts[:, :3, 3] += step * Ts[:, :3, 2]
        ws = np.array([k[2] for k in kept])
        covers = pad_cover(self.mesh, self.tool, Ts, ws)
        out: list[tuple[int, _Kept]] = []
        for j, (T, cover) in enumerate(zip(Ts, covers, strict=True)):
            i, _, w, lev, _ = kept[j]
            if not self.attempt(T, w, self.axis[i], float(cover), torque=False):
                out.append((j, (i, T, w, lev, float(cover))))
        return out

    def _patch_holds(self, kept: list[_Kept]) -> PadPatches:
        """``pad_patches`` of ``kept``, ``ok`` only where friction also holds there: on
        faces off square by the contact's slant, the friction left once the pads'
        push along those faces is carried (``slant_grip_n``) must hold the weight and
        the insertion push ("slips"), and its torque at the patch ("torsion")."""
        Ts, ws = np.array([k[1] for k in kept]), np.array([k[2] for k in kept])
        res = pad_patches(self.mesh, self.tool, Ts, ws)
        grip = slant_grip_n(self.tool, self.friction, res.slant_deg)
        slips = self.weight + self.friction.push_n > grip
        held = self.weight * self._levers(kept, res) <= grip * res.r_eff
        why = tuple(
            w or ("slips" if s else "" if h else "torsion")
            for w, s, h in zip(res.why, slips, held, strict=True)
        )
        return res._replace(ok=res.ok & held & ~slips, why=why)

    def _levers(self, kept: list[_Kept], res: PadPatches) -> NDArray[np.float64]:
        axes = np.array([k[1][:3, 0] for k in kept]).reshape(-1, 3)
        return torsion_lever(np.zeros(3), res.centre, axes, res.line)

    def _count_refusals(self, failed: list[tuple[str, float]]) -> None:
        """Adds the grasps whose pads hold nowhere, as (why, slant in degrees), to the
        report."""
        for why, slant in failed:
            self.rep.pads[why] = self.rep.pads.get(why, 0) + 1
            if why == "slanted":
                self.rep.slant_deg = min(self.rep.slant_deg, slant)
