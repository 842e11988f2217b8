"""Antipodal grasps: where a parallel-jaw gripper can hold a part, ranked best first.

Points sampled on the part's surface cast a ray inwards along their normal;
where it leaves the part, a second point is found. The pair is antipodal when
the two outward normals are opposite within ``normal_cos`` (ASAP and Fabrica
keep pairs whose normals agree to 0.95) and fits the jaws when the width
between them leaves ``open_margin_m`` each side within the stroke. The TCP
sits midway between the points with its x axis along the pair; approach
directions (TCP z) are sampled about that axis (``pairs.py``).

A grasp is kept when the pads, finger links and palm are free: of the part
itself with the jaws open and closed, and of the other parts present and the
floor with each finger over its whole travel from closed on the part to open
around it (the jaws open between neighbours to let go; ``clearance.py``);
and when friction holds the part: both pads pressing with the data sheet's
grip force resist the part's weight and the insertion push (tangential) and
the weight's torque about the grasp axis (torsion), whatever the part's
orientation (``friction.py``).

The pads may hold a part with part of their faces: a part lower than half the
pads, lying on the floor, is held by the pads' tips, the TCP (at the pads'
centre) beyond the part, the tips ``TIP_LOW_M`` short of its far side, when the
faces span ``MIN_OVERLAP_M`` of the pads at least (``slides.py``). Every
grasp kept is checked over a grid of points on each pad (``pad_patches`` in
``contact.py``): closing from the jaws' opening, each pad must bear where
it first touches the part on faces its compliant face conforms to (square to the
axis within ``max_slant_deg`` of ``pads.py``, the axis bisecting the two
faces' normals), and friction, less what the faces' slant takes, is checked on
that contact patch (its torsion at its mean radius, about the axis through its
centre). A
rod or a tube is held by a line across the pads, where the round surface meets
each flat pad; its torsion is counted along that line alone.

What holds the part by its own shape is found once per part and gripper
(``search.py``; the antipodal pairs once per part, whatever the gripper);
this module places those grasps where the part is, against its neighbours and
the floor, once per pose and set of neighbours (the planner asks again for
every order it tries). Ranking (higher is better): the grasp axis near the centroid, pads
fully on the part, and, more weakly, the tool standing out of the assembly and up.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.id_memo import IdMemo
from furniplan.geometry.part import Part
from furniplan.geometry.touching import Touching
from furniplan.grasps.grasp import Grasp, GraspCandidate
from furniplan.grasps.grasp_options import Friction, GraspOptions
from furniplan.grasps.jaws.clearance import Clearance
from furniplan.grasps.jaws.pads import MIN_OVERLAP_M, PAD_COMPLIANCE_M, max_slant_deg
from furniplan.grasps.jaws.pairs import has_opposite_faces
from furniplan.grasps.jaws.search import WORK, Intrinsic, JawReport, intrinsic_grasps
from furniplan.robot.tool import ParallelJawTool

__all__ = ["Friction", "antipodal_candidates", "explain_no_antipodal", "explain_no_antipodal_proof"]

W_LEVER = 1.0
W_PAD = 0.5
W_OUT = 0.25
W_UP = 0.25


def antipodal_candidates(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    options: GraspOptions = GraspOptions(),  # noqa: B008 - frozen, safe as a default
) -> tuple[GraspCandidate, ...]:
    """Antipodal grasps of ``part`` at its final pose in ``assembly``, best first.

    present: the other parts that are obstacles (default: all of them).
    options: the seed, the holding model (``friction``) and the sampling (``jaws``).
    Returns () when none works (``explain_no_antipodal`` says why).
    """
    return _search(part, assembly, tool, present, options)[0]


def explain_no_antipodal(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    options: GraspOptions = GraspOptions(),  # noqa: B008
) -> str:
    """Why ``antipodal_candidates`` (same options) finds nothing; "" when it finds one."""
    return explain_no_antipodal_proof(part, assembly, tool, present=present, options=options)[0]


def explain_no_antipodal_proof(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    options: GraspOptions = GraspOptions(),  # noqa: B008
) -> tuple[str, bool]:
    """``explain_no_antipodal``'s reason, and whether it is proven: a fact of the
    part and the gripper (no two opposite faces on the whole mesh; every opposite
    pair found wider than the stroke; the part heavier than the payload or than
    friction holds at any grasp) rather than the end of a finite sample of grasps
    (every grasp tried collides, or turns in the pads)."""
    found, rep = _search(part, assembly, tool, present, options)
    if found:
        return "", False
    sampling = options.jaws
    label, jaws = f"part {part.name!r}", f"the {tool.label}'s"
    if rep.pairs == 0 or not np.isfinite(rep.narrowest_m):
        text = f"{label} has no two opposite parallel faces for {jaws} pads"
        if has_opposite_faces(part.mesh, sampling.normal_cos):
            return text + f" among the {sampling.samples} surface points sampled", False
        return text, True
    if rep.fitting == 0:
        return (
            f"{label}: its narrowest width between opposite faces is "
            f"{rep.narrowest_m * 1e3:.0f} mm, wider than {jaws} {tool.stroke_m * 1e3:.0f} mm "
            f"stroke (it grips at most {tool.max_width_m * 1e3:.0f} mm, opening "
            f"{tool.open_margin_m * 1e3:.0f} mm round the part)"
        ), True
    if rep.tried == 0 and rep.friction:
        # Payload and total force do not depend on where the part is held; the
        # torque does, and only the pairs sampled were measured.
        return f"{label}: {jaws} grip cannot hold it: {rep.friction[0]}", not rep.torque_only
    hit = ", ".join(sorted(rep.blockers)) or "the part itself"
    tried = (
        f"{rep.tried} parallel grasps tried ({rep.fitting} opposite-face pairs within "
        f"{jaws} stroke)"
    )
    pads = _pad_refusals(rep)
    if pads:
        others = [f"the others put the fingers or palm into {hit}"] if rep.blockers else []
        text = f"{label}: none of the {tried} holds it: " + "; ".join(pads + others)
    else:
        text = f"{label}: every one of the {tried} puts the fingers or palm into {hit}"
    if rep.turned:
        text += (
            f"; of the {rep.slid} slid out to an edge to free the palm, {rep.turned} hold "
            f"it so far from its centre of mass that its weight turns it in the pads"
        )
    return text, False


_INTRINSIC: dict[tuple[object, ...], Intrinsic] = {}
_INTRINSIC_MAX = 64
# The grasps placed where a part is, among the same obstacles, from the same
# intrinsic frames: the planner asks again for each order it tries and for each
# explanation.
_PLACED: IdMemo[tuple[tuple[GraspCandidate, ...], JawReport]] = IdMemo(256)


def forget_searches() -> None:
    """Forget every jaw search remembered, so the next asks afresh: the search's
    settings (``search.ROUNDS``) are not part of what a search is remembered by."""
    _INTRINSIC.clear()
    _PLACED.clear()


def _search(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    present: tuple[str, ...] | None,
    options: GraspOptions,
) -> tuple[tuple[GraspCandidate, ...], JawReport]:
    j = options.jaws
    key = (id(part.mesh), tool, options.friction, part.volume_m3, options.seed, j.samples,
           j.angles, j.normal_cos, j.max_pairs)  # fmt: skip
    known = _INTRINSIC.get(key)
    if known is None or known.mesh is not part.mesh:
        known = intrinsic_grasps(part, tool, options)
        if len(_INTRINSIC) >= _INTRINSIC_MAX:
            _INTRINSIC.pop(next(iter(_INTRINSIC)))
        _INTRINSIC[key] = known
    rep = _copy(known.rep)
    if not known.frames:
        return (), rep
    others = [p for p in assembly.parts
              if p.name != part.name and (present is None or p.name in present)]  # fmt: skip
    held = (known, *(p.mesh for p in others))
    obstacles = tuple((p.name, id(p.mesh), p.T_world_part.tobytes()) for p in others)
    where = (key, id(known), part.T_world_part.tobytes(), assembly.volume_centroid().tobytes(),
             j.clearance_m, obstacles)  # fmt: skip
    placed = _PLACED.get(where, held)
    if placed is not None:
        return placed[0], _copy(placed[1])
    checker = Clearance(part, assembly, present, j.clearance_m)
    found, rep = _place(part, assembly, tool, checker, key, known)
    _PLACED.put(where, held, (found, _copy(rep)))
    return found, rep


def _place(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    checker: Clearance,
    key: tuple[object, ...],
    known: Intrinsic,
) -> tuple[tuple[GraspCandidate, ...], JawReport]:
    """The intrinsic frames of ``known`` placed where ``part`` is, against the parts
    ``checker`` keeps the fingers clear of and the floor (further rounds of frames
    while every one is blocked), best first."""
    mesh = part.mesh
    size = max(float(np.linalg.norm(np.ptp(mesh.vertices, axis=0))), 1e-9)
    away = part.centroid - assembly.volume_centroid()
    away /= max(float(np.linalg.norm(away)), 1e-12)
    out: list[GraspCandidate] = []
    blocked: set[str] = set()
    frames = list(known.frames)
    k = 0
    while True:
        if k == len(frames):
            # Every grasp found so far is blocked here (by the floor, a neighbour):
            # further rounds of pairs, farther from the centre of mass, while any is left.
            if out or not frames or known.resume is None:
                break
            more = known.resume()
            if more is None:
                break
            known = _INTRINSIC[key] = more
            frames = list(known.frames)
            continue
        T, w, lev, cover = frames[k]
        k += 1
        deadline.check(f"antipodal grasps of {part.name!r}: {k} of {len(frames)} placed")
        hits = checker.blockers(tool, T, w)
        WORK.tested += 1
        if hits:
            blocked |= hits
            continue
        out_w = -(part.T_world_part[:3, :3] @ T[:3, 2])  # the way the tool stands out
        score = (
            W_LEVER * (1.0 - lev / size)
            + W_PAD * cover
            + W_OUT * float(out_w @ away)
            + W_UP * float(out_w[2])
        )
        out.append(GraspCandidate(Grasp(T.copy(), -1, w), score, T[:3, 3].copy()))
    out.sort(key=lambda c: -c.score)
    rep = _copy(known.rep)
    rep.blockers |= blocked
    return tuple(out), rep


def _copy(rep: JawReport) -> JawReport:
    """``rep`` with its own containers: later rounds of the cached search add to it."""
    return replace(rep, blockers=set(rep.blockers), friction=list(rep.friction),
                   pads=dict(rep.pads))  # fmt: skip


def _pad_refusals(rep: JawReport) -> list[str]:
    """What the grasps free of the part met where their pads close, in words."""
    n = rep.pads
    out = []
    if n.get("slanted"):
        out.append(
            f"{n['slanted']} free of it meet faces {rep.slant_deg:.1f}° or more off square "
            f"where the pads close (each pad tilted by half the angle between its face and "
            f"the other pad's; the pads' {PAD_COMPLIANCE_M * 1e3:g} mm of give conforms "
            f"to faces within {max_slant_deg():.1f}° of square over the "
            f"{MIN_OVERLAP_M * 1e3:.0f} mm they must bear on: these taper more, or are "
            f"facets of a round surface not opposite each other)"
        )
    if n.get("inside"):
        out.append(f"{n['inside']} would start a pad inside it")
    if n.get("off"):
        out.append(f"{n['off']} have a pad meet another of its faces first, or miss it")
    if n.get("short"):
        out.append(f"{n['short']} touch it over less than {MIN_OVERLAP_M * 1e3:.0f} mm of the pads")
    if n.get("slips"):
        out.append(
            f"{n['slips']} bear on faces so far off square that the friction left cannot "
            f"hold its weight and the insertion push"
        )
    if n.get("torsion"):
        out.append(f"{n['torsion']} touch it too little for friction to hold its weight's torque")
    return out


@dataclass(frozen=True)
class JawSearch:
    """The parallel jaws' ``GraspSearch``: ``antipodal_candidates`` and
    ``explain_no_antipodal_proof`` for one gripper."""

    tool: ParallelJawTool

    def candidates(
        self, part: Part, assembly: Assembly, present: tuple[str, ...] | None, options: GraspOptions
    ) -> tuple[GraspCandidate, ...]:
        return antipodal_candidates(part, assembly, self.tool, present=present, options=options)

    def why_none(
        self,
        part: Part,
        assembly: Assembly,
        present: tuple[str, ...] | None,
        contacts: Touching | None,
        friction: Friction,
    ) -> tuple[str, bool]:
        options = GraspOptions(friction=friction)
        return explain_no_antipodal_proof(
            part, assembly, self.tool, present=present, options=options
        )
