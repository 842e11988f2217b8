"""Antipodal grasps: where a parallel-jaw gripper can hold a part, ranked best first.

Points sampled on the part's surface cast a ray inwards along their normal;
where it leaves the part, a second point is found. The pair is antipodal when
the two outward normals are opposite within ``normal_cos`` (ASAP and Fabrica
keep pairs whose normals agree to 0.95) and fits the jaws when the width
between them leaves ``open_margin_m`` each side within the stroke. The TCP
sits midway between the points with its x axis along the pair; approach
directions (TCP z) are sampled about that axis.

A grasp is kept when the pads, finger links and palm are free: of the part
itself with the jaws open and closed, and of the other parts present and the
floor with each finger over its whole travel from closed on the part to open
around it (the jaws open between neighbours to let go); and when friction
holds the part: both pads pressing with the data sheet's grip force resist
the part's weight and the insertion push (tangential) and the weight's torque
about the grasp axis (torsion), whatever the part's orientation.

The pads may hold a part with part of their faces: a part lower than half the
pads, lying on the floor, is held by the pads' tips, the TCP (at the pads'
centre) beyond the part, the tips ``_TIP_LOW_M`` short of its far side, when the
faces span ``_MIN_OVERLAP_M`` of the pads at least. Every grasp kept is checked
over a grid of points on each pad (``_pad_patches``): closing from the jaws'
opening, each pad meets faces square to the axis where it first touches the
part, and the torsion is checked on that contact patch (its mean radius, about
the axis through its centre).

Ranking (higher is better): the grasp axis near the centroid, pads fully on
the part, and, more weakly, the tool standing out of the assembly and up.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, transform3s
from furniplan.geometry.part import Part
from furniplan.robot.grasp import Grasp
from furniplan.robot.grasps import GraspCandidate
from furniplan.robot.tool import ParallelJawTool

W_LEVER = 1.0
W_PAD = 0.5
W_OUT = 0.25
W_UP = 0.25
G_M_S2 = 9.81
_MIN_WIDTH_M = 0.001  # sheet steel (1.5 mm walls) is gripped by its edge; slivers are not
_PAD_GRID = 3  # pad points per side checked on the part, per direction
_SQUARE_DEG = 0.2  # the grasp axis square to the faces it meets (the simulator: 0.25°)
_TIP_ROOM_M = 0.006  # fingertips stop this short of a part's far side (to lie on it)
_TIP_LOW_M = 0.0035  # or, for a part too thin for that, this short (the staging clearance 3 mm)
_MIN_OVERLAP_M = 0.008  # a fingertip grasp's pads cover the faces this far along the fingers
_PATCH_GRID = (5, 12)  # pad points across (TCP y) and along (TCP z) each pad, contact patch
_PATCH_TOL_M = 5e-5  # pad points this near the pad's first contact touch the part
_ROUNDS = 3  # rounds of ``max_pairs`` pairs tried while grasps work on too few pairs
_MAX_ROUNDS = 8  # and while every grasp found is blocked where the part is held
_ENOUGH_PAIRS = 6  # grasp centres that end the rounds


@dataclass(frozen=True)
class Friction:
    """The holding model: pad friction coefficient, density (kg/m^3) used for the
    part's mass, and the push (N) the arm exerts when inserting the part."""

    mu: float = 0.5
    density_kg_m3: float = 700.0
    push_n: float = 20.0


@dataclass
class _Report:
    """What the search found, for explanations (widths in metres)."""

    pairs: int = 0
    narrowest_m: float = np.inf
    fitting: int = 0
    friction: list[str] = field(default_factory=list)
    blockers: set[str] = field(default_factory=set)
    tried: int = 0
    torque_only: bool = False  # friction fails only by the torque at the levers sampled
    slid: int = 0  # grasps slid to an edge (``_edge_shift``)
    turned: int = 0  # of those, how many the weight turns in the pads


def antipodal_candidates(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    friction: Friction = Friction(),  # noqa: B008 - frozen, safe as a default
    seed: int = 0,
    samples: int = 600,
    angles: int = 12,
    normal_cos: float = 0.95,
    max_pairs: int = 40,
    clearance_m: float = 0.002,
) -> tuple[GraspCandidate, ...]:
    """Antipodal grasps of ``part`` at its final pose in ``assembly``, best first.

    present: the other parts that are obstacles (default: all of them).
    samples: surface points cast; angles: approach directions per pair;
    max_pairs: pairs tried (best lever first, spread over the part).
    Returns () when none works (``explain_no_antipodal`` says why).
    """
    return _search(part, assembly, tool, present, friction, seed, samples, angles, normal_cos,
                   max_pairs, clearance_m)[0]  # fmt: skip


def explain_no_antipodal(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    friction: Friction = Friction(),  # noqa: B008
    seed: int = 0,
) -> str:
    """Why ``antipodal_candidates`` (same options) finds nothing; "" when it finds one."""
    return explain_no_antipodal_proof(
        part, assembly, tool, present=present, friction=friction, seed=seed
    )[0]


def explain_no_antipodal_proof(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    *,
    present: tuple[str, ...] | None = None,
    friction: Friction = Friction(),  # noqa: B008
    seed: int = 0,
) -> tuple[str, bool]:
    """``explain_no_antipodal``'s reason, and whether it is proven: a fact of the
    part and the gripper (no two opposite faces on the whole mesh; every opposite
    pair found wider than the stroke; the part heavier than the payload or than
    friction holds at any grasp) rather than the end of a finite sample of grasps
    (every grasp tried collides, or turns in the pads)."""
    found, rep = _search(part, assembly, tool, present, friction, seed, 600, 12, 0.95, 40, 0.002)
    if found:
        return "", False
    label, jaws = f"part {part.name!r}", f"the {tool.label}'s"
    if rep.pairs == 0 or not np.isfinite(rep.narrowest_m):
        text = f"{label} has no two opposite parallel faces for {jaws} pads"
        if _has_opposite_faces(part.mesh, 0.95):
            return text + " among the 600 surface points sampled", False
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
    text = (
        f"{label}: every one of the {rep.tried} parallel grasps tried "
        f"({rep.fitting} opposite-face pairs within {jaws} stroke) puts the fingers or "
        f"palm into {hit}"
    )
    if rep.turned:
        text += (
            f"; of the {rep.slid} slid out to an edge to free the palm, {rep.turned} hold "
            f"it so far from its centre of mass that its weight turns it in the pads"
        )
    return text, False


def _has_opposite_faces(mesh: trimesh.Trimesh, normal_cos: float) -> bool:
    """Whether any two of the mesh's faces have normals opposite within ``normal_cos``."""
    n = np.unique(np.round(mesh.face_normals, 4), axis=0)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    # |a + b|^2 = 2 + 2 a.b: a.b <= -cos  <=>  |a - (-b)| <= sqrt(2 - 2 cos).
    dist, _ = cKDTree(n).query(-n, distance_upper_bound=np.sqrt(2.0 - 2.0 * normal_cos) + 1e-3)
    return bool(np.isfinite(dist).any())


@dataclass(frozen=True)
class _Intrinsic:
    """What the search finds from the part's own shape and weight alone, whatever
    its pose and the other parts: the report so far, and the frames that keep
    clear of the part itself, with their widths, lever arms and pad cover."""

    mesh: trimesh.Trimesh  # kept so the cache key (its id) stays this mesh's
    rep: _Report
    frames: tuple[tuple[NDArray[np.float64], float, float, float], ...]  # (T, w, lever, cover)
    # Another round of pairs: the same, with the frames of that round added (None when
    # every round has been tried or no pair is left).
    resume: Callable[[], _Intrinsic | None] | None = None


_INTRINSIC: dict[tuple[object, ...], _Intrinsic] = {}
_INTRINSIC_MAX = 64


def _search(
    part: Part,
    assembly: Assembly,
    tool: ParallelJawTool,
    present: tuple[str, ...] | None,
    friction: Friction,
    seed: int,
    samples: int,
    angles: int,
    normal_cos: float,
    max_pairs: int,
    clearance_m: float,
) -> tuple[tuple[GraspCandidate, ...], _Report]:
    key = (id(part.mesh), tool, friction, part.volume_m3, seed, samples, angles, normal_cos,
           max_pairs)  # fmt: skip
    known = _INTRINSIC.get(key)
    if known is None or known.mesh is not part.mesh:
        known = _intrinsic(part, tool, friction, seed, samples, angles, normal_cos, max_pairs)
        if len(_INTRINSIC) >= _INTRINSIC_MAX:
            _INTRINSIC.pop(next(iter(_INTRINSIC)))
        _INTRINSIC[key] = known
    rep = replace(known.rep, blockers=set(known.rep.blockers), friction=list(known.rep.friction))
    if not known.frames:
        return (), rep
    mesh = part.mesh
    size = max(float(np.linalg.norm(np.ptp(mesh.vertices, axis=0))), 1e-9)
    away = part.centroid - assembly.volume_centroid()
    away /= max(float(np.linalg.norm(away)), 1e-12)
    checker = _Clearance(part, assembly, present, clearance_m)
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
    rep = replace(known.rep, blockers=set(known.rep.blockers) | blocked,
                  friction=list(known.rep.friction))  # fmt: skip
    return tuple(out), rep


def _intrinsic(
    part: Part,
    tool: ParallelJawTool,
    friction: Friction,
    seed: int,
    samples: int,
    angles: int,
    normal_cos: float,
    max_pairs: int,
) -> _Intrinsic:
    """The pose-free half of ``_search`` (see ``_Intrinsic``)."""
    rep = _Report()
    mesh = part.mesh
    p, q, width = _pairs(mesh, samples, seed, normal_cos)
    rep.pairs = len(width)
    # Thinner than a grip can be is no width to grip (a sliver, coincident faces).
    thick = width >= _MIN_WIDTH_M
    rep.narrowest_m = float(width[thick].min()) if thick.any() else np.inf
    fit = thick & (width <= tool.max_width_m)
    p, q, width = p[fit], q[fit], width[fit]
    rep.fitting = len(width)
    if not len(width):
        return _Intrinsic(mesh, rep, ())
    axis = (q - p) / width[:, None]
    centre = 0.5 * (p + q)
    # Distance of the centroid (the part frame's origin) from each grasp axis.
    lever = np.linalg.norm(np.cross(-centre, axis), axis=1)
    held = _holds(part, tool, friction, lever, rep)
    order = [i for i in np.argsort(lever, kind="stable") if held[i]]
    checker = _SelfClearance(part)
    torque_ok = _torque_limit(part, tool, friction)

    weight = part.volume_m3 * friction.density_kg_m3 * G_M_S2

    def attempt(
        T: NDArray[np.float64], w: float, ax: NDArray[np.float64], cover: float,
        torque: bool = True,
    ) -> str:  # fmt: skip
        """What keeps one grasp frame from working on the part alone ("" if nothing)."""
        rep.tried += 1
        deadline.check(f"antipodal grasps of {part.name!r}: {rep.tried} tried")
        if torque and not torque_ok(float(np.linalg.norm(np.cross(-T[:3, 3], ax)))):
            return "friction"
        if cover <= 0.0:
            return "empty space beside the part (the pads miss it)"
        return "the part itself" if checker.collides(tool, T, w) else ""

    def grasps_of(picked: list[int]) -> list[tuple[int, NDArray[np.float64], float, float, float]]:
        """The frames of the pairs ``picked`` that work on the part alone, each with
        its pair's index, width, lever arm and pad cover."""
        # Every frame of every pair picked, its pads' cover cast in one batch of rays.
        which = [i for i in picked for _ in range(angles)]
        frames = [T for i in picked for T in _frames(centre[i], axis[i], angles)]
        widths = width[which]
        covers = list(_pad_cover(mesh, tool, np.array(frames), widths))
        results = [attempt(T, float(widths[k]), axis[which[k]], float(covers[k]))
                   for k, T in enumerate(frames)]  # fmt: skip
        # Where the palm or fingers would enter the part (a panel gripped far from its
        # edge), the grasp slid towards the edge behind the pads.
        inner = [k for k, why in enumerate(results) if why == "the part itself"]
        slid = _edge_shift(mesh, tool, np.array([frames[k] for k in inner]).reshape(-1, 4, 4),
                           widths[inner])  # fmt: skip
        moved = [(k, T) for k, T in zip(inner, slid, strict=True) if T is not None]
        slid_cover = _pad_cover(mesh, tool, np.array([T for _, T in moved]).reshape(-1, 4, 4),
                                widths[[k for k, _ in moved]])  # fmt: skip
        for (k, T), cover in zip(moved, slid_cover, strict=True):
            rep.slid += 1
            results[k] = attempt(T, float(widths[k]), axis[which[k]], float(cover))
            rep.turned += results[k] == "friction"
            frames[k], covers[k] = T, float(cover)
        kept: list[tuple[int, NDArray[np.float64], float, float, float]] = []
        for k, why in enumerate(results):
            if why:
                if why != "friction":
                    rep.blockers.add(why)
                continue
            lev = float(np.linalg.norm(np.cross(-frames[k][:3, 3], axis[which[k]])))
            kept.append((which[k], frames[k], float(widths[k]), lev, float(covers[k])))
        # Each working grasp whose fingertips reach past the part's far side, also drawn
        # back: lying on that side, the part is picked with the fingers above the floor.
        # A part thinner than the pads is then held by the pads' tips alone (the TCP,
        # at the pads' centre, beyond the part), over ``_MIN_OVERLAP_M`` at least.
        good = [k for k, why in enumerate(results) if not why]
        shallow = _tip_shift(mesh, tool, np.array([frames[k] for k in good]).reshape(-1, 4, 4),
                             widths[good])  # fmt: skip
        drawn = [(k, T) for k, T in zip(good, shallow, strict=True) if T is not None]
        # The torque is checked on the pads' contact patch below.
        drawn = [
            (k, T)
            for k, T in drawn
            if not attempt(T, float(widths[k]), axis[which[k]], 1.0, torque=False)
        ]
        drawn_T = np.array([T for _, T in drawn]).reshape(-1, 4, 4)
        drawn_cover = _pad_cover(mesh, tool, drawn_T, widths[[k for k, _ in drawn]])
        for (k, T), cover in zip(drawn, drawn_cover, strict=True):
            lev = float(np.linalg.norm(np.cross(-T[:3, 3], axis[which[k]])))
            kept.append((which[k], T, float(widths[k]), lev, float(cover)))
        # Each pad closes from the jaws' opening along the grasp axis at every point of
        # its face: where it first meets the part it must meet faces square to the axis
        # (the simulator checks the same, to 0.25°), over a patch ``_MIN_OVERLAP_M``
        # long at least, and the torsional friction of that patch must hold the
        # weight's torque about the grasp axis through the patch's centre.
        if kept:
            Ts, ws = np.array([k[1] for k in kept]), np.array([k[2] for k in kept])
            square, centre_p, r_eff, _ = _pad_patches(mesh, tool, Ts, ws)
            if not square.all():
                rep.blockers.add("the part itself")  # slanted where the pads close
            lev_p = np.linalg.norm(np.cross(-centre_p, Ts[:, :3, 0]), axis=1)
            held_p = square & (weight * lev_p <= 2.0 * friction.mu * tool.grip_force_n * r_eff)
            kept = [
                (k[0], k[1], k[2], float(lp), k[4])
                for k, ok, lp in zip(kept, held_p, lev_p, strict=True)
                if ok
            ]
        return kept

    # Pairs in rounds, each spread over the families of pairs not tried yet, until
    # grasps on enough pairs work: a part whose many slanted faces (a funnel, a
    # bent sheet) make many small families is tried beyond their first pairs. Later
    # rounds, up to ``_MAX_ROUNDS``, are left for when every grasp found is blocked
    # where the part must be held (``_Intrinsic.resume``).
    kept: list[tuple[NDArray[np.float64], float, float, float]] = []
    working: set[int] = set()  # the pairs with a grasp that works
    state: dict[str, list[int]] = {"left": order, "tried": []}

    def one_round() -> bool:
        """Tries the next round of pairs; False when no pair is left."""
        left, tried = state["left"], state["tried"]
        picked = _spread(centre, axis, width, left, 0.5 * tool.pad_width_m, max_pairs,
                         tried if tried else None)  # fmt: skip
        if not picked:
            return False
        taken = set(picked)
        state["left"], state["tried"] = [i for i in left if i not in taken], tried + picked
        found = grasps_of(picked)
        kept.extend(k[1:] for k in found)
        working.update(k[0] for k in found)
        return True

    def snapshot(rounds: int, more: bool) -> _Intrinsic:
        def resume() -> _Intrinsic | None:
            return snapshot(rounds + 1, one_round()) if rounds < _MAX_ROUNDS else None

        return _Intrinsic(mesh, rep, tuple(kept), resume if more else None)

    rounds, more = 0, True
    while rounds < _ROUNDS and more and len(working) < _ENOUGH_PAIRS:
        more = one_round()
        rounds += 1
    return snapshot(rounds, more and bool(state["left"]))


def _square_at_tcp(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether each pad, closing along the grasp axis through the TCP from the
    jaws' opening round the part (``w`` (n,) wide) towards the TCP, first meets a
    face of the part that faces it, square to the axis within ``_SQUARE_DEG``. A
    bore or pocket between the pads is never touched, so it does not count."""
    n = len(T)
    x, c = T[:, :3, 0], T[:, :3, 3]
    half = 0.5 * np.array([tool.approach_width_m(float(v)) for v in w])
    out = np.vstack([x, -x])  # each pad's side, from the TCP
    start = np.vstack([c, c]) + np.r_[half, half][:, None] * out
    hit, ray, tri = _first_hits(mesh, start, -out)
    ok = np.zeros(2 * n, dtype=bool)
    dist = np.linalg.norm(hit - start[ray], axis=1)
    facing = np.einsum("ij,ij->i", mesh.face_normals[tri], out[ray])
    ok[ray] = (dist <= np.r_[half, half][ray]) & (facing >= np.cos(np.radians(_SQUARE_DEG)))
    return np.asarray(ok[:n] & ok[n:])


def _pad_patches(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Where the pads of each grasp ``T`` (n, 4, 4) T_part_tcp, gripping ``w`` (n,)
    wide, hold the part: (ok, centre, r_eff, overlap).

    Each pad closes from the jaws' opening towards the TCP along the grasp axis; a
    grid of points over its face (``_PATCH_GRID``, each a cell's centre) meets the
    part where it first does from outside (a bore or pocket between the pads is
    never touched). A pad point that starts inside the part is a miss. The pad
    stops at its first contact; its patch is the points touching within
    ``_PATCH_TOL_M`` of it. ok: every patch point on both pads meets a face that
    faces it, square to the axis within ``_SQUARE_DEG``, each pad's contact
    ``w``/2 from the TCP (to 0.5 mm), and the points both pads touch span
    ``_MIN_OVERLAP_M`` along the fingers. centre (n, 3): the middle of the points
    both pads touch, in the part frame, on the grasp axis's line; r_eff (n,): the
    mean distance of those points from it (the pads' torsional friction is μ F
    r_eff each), at most the whole pad's (``_r_eff``); overlap (n,): their span
    along the fingers, a cell's length per row, metres."""
    n = len(T)
    ok = np.zeros(n, dtype=bool)
    centre = np.zeros((n, 3))
    r_eff = np.zeros(n)
    overlap = np.zeros(n)
    if not n:
        return ok, centre, r_eff, overlap
    ny, nz = _PATCH_GRID
    gy = ((np.arange(ny) + 0.5) / ny - 0.5) * tool.pad_width_m
    gz = ((np.arange(nz) + 0.5) / nz - 0.5) * tool.pad_length_m
    YY, ZZ = np.meshgrid(gy, gz, indexing="ij")
    off = np.stack([YY.ravel(), ZZ.ravel()], axis=1)  # (k, 2)
    k = len(off)
    x, y, z, c = T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3]
    half = 0.5 * np.array([tool.approach_width_m(float(v)) for v in w])
    touch = np.zeros((2, n, k), dtype=bool)
    depth = np.full((2, n, k), -np.inf)  # along the pad's outward side, from the TCP plane
    square = np.ones((2, n, k), dtype=bool)
    inside = np.zeros((2, n, k), dtype=bool)
    # Each pad point closes from the open pad inwards over the opening's half; only
    # the triangles near the pads are tested (the open pads are free of the part:
    # ``_SelfClearance``; a first surface met that faces away still counts as the
    # pad starting inside).
    tris = mesh.triangles
    t_lo, t_hi = tris.min(axis=1), tris.max(axis=1)
    normals = mesh.face_normals
    corner = np.array([[a, b, e] for a in (-1, 1) for b in (-1, 1) for e in (-1, 1)], float)
    for i in range(n):
        reach = np.array([half[i] + 1e-3, 0.5 * tool.pad_width_m, 0.5 * tool.pad_length_m])
        box = c[i] + (corner * reach) @ np.stack([x[i], y[i], z[i]])
        near = np.flatnonzero(
            np.all(t_lo <= box.max(axis=0) + 1e-6, axis=1)
            & np.all(t_hi >= box.min(axis=0) - 1e-6, axis=1)
        )
        if not len(near):
            continue
        for side, s in enumerate((1.0, -1.0)):
            out = s * x[i]
            start = c[i] + half[i] * out + off[:, :1] * y[i] + off[:, 1:] * z[i]
            t, tri = _segment_first_hits(tris[near], start, -out, half[i])
            hit = np.isfinite(t)
            facing = normals[near][tri[hit]] @ out
            touch[side, i, hit] = facing > 0.0
            inside[side, i, hit] = facing <= 0.0
            depth[side, i, hit] = half[i] - t[hit]
            square[side, i, hit] = facing >= np.cos(np.radians(_SQUARE_DEG))
    depth = np.where(touch, depth, -np.inf)
    contact = depth.max(axis=2)  # (2, n) each pad's first contact, from the TCP plane
    patch = touch & (depth >= contact[:, :, None] - _PATCH_TOL_M)
    good = np.all(~patch | square, axis=(0, 2)) & ~inside.any(axis=(0, 2))
    good &= np.all(np.abs(contact - 0.5 * w[None]) <= 5e-4, axis=0)
    both = patch[0] & patch[1]
    cell = tool.pad_length_m / nz
    full = _r_eff(tool)
    for i in np.flatnonzero(good & both.any(axis=1)).tolist():
        pts = off[both[i]]
        rows = np.unique(np.round(pts[:, 1] / cell, 3))
        overlap[i] = len(rows) * cell
        mid = pts.mean(axis=0)
        centre[i] = c[i] + mid[0] * y[i] + mid[1] * z[i]
        r_eff[i] = min(float(np.linalg.norm(pts - mid, axis=1).mean()), full)
        ok[i] = overlap[i] >= _MIN_OVERLAP_M - 1e-9
    return ok, centre, r_eff, overlap


def _segment_first_hits(
    tris: NDArray[np.float64], origins: NDArray[np.float64], d: NDArray[np.float64], t_max: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(t, triangle) of each ray's nearest hit of ``tris`` (m, 3, 3) from ``origins``
    (k, 3) along ``d`` (3,) within (0, t_max] (t inf where none; Möller–Trumbore)."""
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    pv = np.cross(d, e2)  # (m, 3)
    det = np.einsum("ij,ij->i", e1, pv)
    good = np.abs(det) > 1e-15
    inv = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
    tv = origins[:, None] - tris[None, :, 0]  # (k, m, 3)
    u = np.einsum("kmj,mj->km", tv, pv) * inv
    qv = np.cross(tv, e1[None])
    v = (qv @ d) * inv
    t = np.einsum("kmj,mj->km", qv, e2) * inv
    ok = good & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1.0 + 1e-9) & (t > 1e-9) & (t <= t_max)
    t = np.where(ok, t, np.inf)
    tri = np.argmin(t, axis=1)
    return t[np.arange(len(t)), tri], tri


def _pairs(
    mesh: trimesh.Trimesh, samples: int, seed: int, normal_cos: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(p, q, width): surface points, where their inward rays leave the part, and the
    distance between, for the antipodal pairs among ``samples`` sampled points.

    A ray gives two pairs where it leaves the part more than once: where it first
    leaves (a wall, a panel's thickness) and where it last does (across a tube or
    a hollow profile, whose outer walls the pads close on)."""
    points, faces = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    normals = mesh.face_normals[faces]
    ps, qs = [], []
    for hit, ray, tri in _first_and_last_hits(mesh, points, -normals):
        opposite = np.einsum("ij,ij->i", normals[ray], mesh.face_normals[tri]) <= -normal_cos
        ps.append(points[ray][opposite])
        qs.append(hit[opposite])
    p, q = np.vstack(ps), np.vstack(qs)
    width = np.linalg.norm(q - p, axis=1)
    # A ray leaving once gives the same pair twice: keep one.
    n_first = len(ps[0])
    dup = np.zeros(len(p), dtype=bool)
    if n_first and len(p) > n_first:
        first = {np.round(np.r_[a, b], 9).tobytes() for a, b in zip(ps[0], qs[0], strict=True)}
        dup[n_first:] = [np.round(np.r_[a, b], 9).tobytes() in first
                         for a, b in zip(ps[1], qs[1], strict=True)]  # fmt: skip
    return p[~dup], q[~dup], width[~dup]


def _first_hits(
    mesh: trimesh.Trimesh, origins: NDArray[np.float64], dirs: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """(hit, ray, triangle) of each ray's nearest hit ahead of its origin (the
    triangle a ray starts on is not a hit)."""
    return _first_and_last_hits(mesh, origins, dirs)[0]


def _first_and_last_hits(
    mesh: trimesh.Trimesh, origins: NDArray[np.float64], dirs: NDArray[np.float64]
) -> tuple[tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]], ...]:
    """``_first_hits``, and the same for each ray's farthest hit."""
    hit, ray, tri = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    if not len(ray):
        none = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return none, none
    ahead = np.einsum("ij,ij->i", hit - origins[ray], dirs[ray])
    keep = ahead > 1e-7 * max(float(mesh.scale), 1e-9)
    hit, ray, tri, ahead = hit[keep], ray[keep], tri[keep], ahead[keep]
    out = []
    for key in (ahead, -ahead):
        order = np.lexsort((key, ray))
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]] if len(order) else order
        out.append((hit[first], ray[first], tri[first]))
    return tuple(out)


def _holds(
    part: Part, tool: ParallelJawTool, friction: Friction, lever: NDArray[np.float64], rep: _Report
) -> NDArray[np.bool_]:
    """(n,) whether friction holds the part at each pair's lever arm (metres)."""
    mass = part.volume_m3 * friction.density_kg_m3
    weight = mass * G_M_S2
    grip = 2.0 * friction.mu * tool.grip_force_n  # two pads, each pressing grip_force_n
    if mass > tool.payload_kg:
        rep.friction.append(
            f"it weighs {mass:.1f} kg (at {friction.density_kg_m3:.0f} kg/m³), more than the "
            f"{tool.payload_kg:g} kg payload"
        )
        return np.zeros(len(lever), dtype=bool)
    if weight + friction.push_n > grip:
        rep.friction.append(
            f"its weight {weight:.0f} N and the {friction.push_n:.0f} N insertion push exceed "
            f"the {grip:.0f} N of friction (μ = {friction.mu:g}, {tool.grip_force_n:.0f} N grip)"
        )
        return np.zeros(len(lever), dtype=bool)
    r_eff = _r_eff(tool)
    ok = weight * lever <= grip * r_eff
    if not ok.any():
        rep.torque_only = True
        rep.friction.append(
            f"its weight ({weight:.0f} N) turns it in the pads at every grasp: "
            f"{weight * lever.min():.2f} N·m at the nearest ({lever.min() * 1e3:.0f} mm from "
            f"its centre of mass), the pads hold {grip * r_eff:.2f} N·m"
        )
    return np.asarray(ok)


def _r_eff(tool: ParallelJawTool) -> float:
    """Torsional friction of a pad: μ F times the pads' mean distance from their centre."""
    u = (np.arange(8) + 0.5) / 8 - 0.5
    gu, gv = np.meshgrid(u * tool.pad_width_m, u * tool.pad_length_m)
    return float(np.hypot(gu, gv).mean())


def _torque_limit(part: Part, tool: ParallelJawTool, friction: Friction):  # noqa: ANN202
    """lever (m) → whether the pads' torsional friction holds the weight's torque."""
    weight = part.volume_m3 * friction.density_kg_m3 * G_M_S2
    limit = 2.0 * friction.mu * tool.grip_force_n * _r_eff(tool)
    return lambda lever: weight * lever <= limit


def _edge_shift(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` slid along its approach so the part's edge behind the pads lies midway
    between the pads' top and the palm's face: the pads stay whole on the faces,
    the palm stands off the edge. None where there is no such edge (the ray back
    towards the flange does not leave the part, or leaves it near enough already)
    or the faces do not go on parallel, ``w`` apart, at the slid centre.

    T: (n, 4, 4) T_part_tcp with x the grasp axis, z the approach; w: (n,) widths, metres.
    """
    want = 0.5 * (0.5 * tool.pad_length_m + tool.length_m - tool.palm_depth_m)
    return _slide(mesh, T, w, -1.0, want)


def _tip_shift(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` drawn back along its approach so the fingertips stop ``_TIP_ROOM_M``
    short of the part's far side: a grasp the part can be picked with lying on
    that side, the fingers clear of the floor (the pads then cover less of the
    faces). Where the faces do not go on at the drawn-back centre (a part thinner
    than the pads), the tips stop ``_TIP_LOW_M`` short instead, the TCP beyond the
    part: a fingertip grasp, kept when the part's faces span ``_MIN_OVERLAP_M`` of
    the pads at least (``_pad_patches`` checks the contact). None where the tips
    stop short of the far side already, or the part is too thin for either."""
    half = 0.5 * tool.pad_length_m
    out = _slide(mesh, T, w, 1.0, half + _TIP_ROOM_M)
    n = len(T)
    if not n:
        return out
    c, z = T[:, :3, 3], T[:, :3, 2]
    far = np.full(n, np.nan)
    near = np.full(n, np.nan)
    for look, into in ((1.0, far), (-1.0, near)):
        hit, ray, _ = _first_hits(mesh, c, look * z)
        into[ray] = np.linalg.norm(hit - c[ray], axis=1)
    for i in range(n):
        if out[i] is not None or not (np.isfinite(far[i]) and np.isfinite(near[i])):
            continue
        move = half + _TIP_LOW_M - far[i]
        if move <= 1e-4 or far[i] + near[i] - _TIP_LOW_M < _MIN_OVERLAP_M:
            continue
        Ti = T[i].copy()
        Ti[:3, 3] = c[i] - move * z[i]
        out[i] = Ti
    return out


def _slide(
    mesh: trimesh.Trimesh,
    T: NDArray[np.float64],
    w: NDArray[np.float64],
    look: float,
    want: float,
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` moved back along its approach (towards the flange) so that the part's
    boundary, seen from the TCP along ``look`` × the approach, lies ``want`` away:
    behind (look −1) when it lies farther, ahead (look +1) when nearer."""
    n = len(T)
    out: list[NDArray[np.float64] | None] = [None] * n
    if not n:
        return out
    x, z, c = T[:, :3, 0], T[:, :3, 2], T[:, :3, 3]
    hit, ray, _ = _first_hits(mesh, c, look * z)
    dist = np.full(n, np.nan)
    dist[ray] = np.linalg.norm(hit - c[ray], axis=1)  # the TCP to the boundary
    move = dist - want if look < 0 else want - dist
    go = np.flatnonzero(move > 1e-4)
    if not len(go):
        return out
    c2 = c[go] - move[go][:, None] * z[go]
    # The faces go on under the slid pads: each side's surface at w/2 from the centre.
    hit, ray, tri = _first_hits(mesh, np.vstack([c2, c2]), np.vstack([x[go], -x[go]]))
    m = len(go)
    d = np.full(2 * m, np.inf)
    d[ray] = np.linalg.norm(hit - np.vstack([c2, c2])[ray], axis=1)
    level = np.zeros(2 * m)
    level[ray] = np.abs(
        np.einsum("ij,ij->i", mesh.face_normals[tri], np.vstack([x[go], x[go]])[ray])
    )
    ok = (np.abs(d - 0.5 * np.r_[w[go], w[go]]) <= 5e-4) & (level >= 0.95)
    for i in np.flatnonzero(ok[:m] & ok[m:]).tolist():
        Ti = T[go[i]].copy()
        Ti[:3, 3] = c2[i]
        out[int(go[i])] = Ti
    return out


def _spread(
    centre: NDArray[np.float64],
    axis: NDArray[np.float64],
    width: NDArray[np.float64],
    order: list[int],
    gap: float,
    k: int,
    before: list[int] | None = None,
) -> list[int]:
    """Up to ``k`` of ``order`` (best first), each ``gap`` from those taken before,
    taken in turn from each family of pairs (the same axis up to sign and the same
    width to the millimetre, best family first): a groove through the centre
    must not use up every pick before the panel's own thickness is tried.

    before: pairs tried in earlier rounds; when given, each family's pick is instead
    the one farthest from its family's pairs tried so far (a plate's rim, after
    the pairs nearest the centre of mass failed), down to ``gap``."""
    lead = np.argmax(np.abs(axis) > 1e-6, axis=1)  # each axis's first non-zero component
    sign = np.sign(axis[np.arange(len(axis)), lead])
    key = np.column_stack([np.round(axis * sign[:, None], 1), np.round(width * 1e3)])
    families: dict[tuple[float, ...], list[int]] = {}
    for i in order:
        families.setdefault(tuple(key[i].tolist()), []).append(int(i))
    queues = list(families.values())  # in order of each family's best pair
    taken: list[int] = []
    mine: dict[int, list[int]] = {id(q): [] for q in queues}  # each family's pairs tried
    if before is not None:
        for i in before:
            fam = families.get(tuple(key[i].tolist()))
            if fam is not None:
                mine[id(fam)].append(int(i))
    while queues and len(taken) < k:
        left = []
        for queue in queues:
            near = mine[id(queue)]
            if before is not None and near:
                d = np.linalg.norm(centre[queue][:, None] - centre[near][None], axis=2).min(axis=1)
                best = int(np.argmax(d))
                i = queue.pop(best)
                if d[best] >= gap:
                    taken.append(i)
                    near.append(i)
                else:
                    queue.clear()  # the family is covered
            else:
                while queue:
                    i = queue.pop(0)
                    if all(np.linalg.norm(centre[i] - centre[j]) >= gap for j in taken):
                        taken.append(i)
                        near.append(i)
                        break
            if queue:
                left.append(queue)
            if len(taken) == k:
                break
        queues = left
    return taken


def _frames(
    centre: NDArray[np.float64], axis: NDArray[np.float64], angles: int
) -> list[NDArray[np.float64]]:
    """T_part_tcp at ``centre``: x along the grasp axis, z turned about it in ``angles`` steps."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    out = []
    for k in range(angles):
        a = 2.0 * np.pi * k / angles
        z = np.cos(a) * e1 + np.sin(a) * e2
        T = np.eye(4)
        T[:3, :3] = np.column_stack([axis, np.cross(z, axis), z])
        T[:3, 3] = centre
        out.append(T)
    return out


def _pad_cover(
    mesh: trimesh.Trimesh,
    tool: ParallelJawTool,
    T: NDArray[np.float64],
    w: NDArray[np.float64],
    each: bool = False,
) -> NDArray[np.float64]:
    """(n,) fraction of points over both pads under which the part's surface lies in
    the pad's plane (within 1 mm): 1 when the pads sit fully on the part; with
    ``each``, the smaller of the two pads' fractions.

    T: (n, 4, 4) T_part_tcp; w: (n,) the widths gripped, metres."""
    if not len(T):
        return np.zeros(0)
    u = np.linspace(-0.4, 0.4, _PAD_GRID)
    gy, gz = np.meshgrid(u * tool.pad_width_m, u * tool.pad_length_m)
    off = np.stack([gy.ravel(), gz.ravel()], axis=1)  # (k, 2)
    x, y, z, c = T[:, None, :3, 0], T[:, None, :3, 1], T[:, None, :3, 2], T[:, None, :3, 3]
    standoff = 0.01
    origins, dirs = [], []
    for s in (-1.0, 1.0):
        base = c + s * (0.5 * w[:, None, None] + standoff) * x
        origins.append(base + off[None, :, :1] * y + off[None, :, 1:] * z)
        dirs.append(np.broadcast_to(-s * x, origins[-1].shape))
    o = np.concatenate(origins, axis=1).reshape(-1, 3)
    d = np.concatenate(dirs, axis=1).reshape(-1, 3)
    hit, ray, _ = _first_hits(mesh, o, d)
    dist = np.full(len(o), np.inf)
    dist[ray] = np.linalg.norm(hit - o[ray], axis=1)
    on = (np.abs(dist - standoff) <= 1e-3).reshape(len(T), 2, -1)
    per_pad = on.mean(axis=2)
    return np.asarray(per_pad.mean(axis=1) if not each else per_pad.min(axis=1), dtype=float)


class _SelfClearance:
    """The fingers and palm against the part itself."""

    def __init__(self, part: Part) -> None:
        self.model = bvh(part.mesh)
        self.req, self.res = coal.CollisionRequest(), coal.CollisionResult()

    def collides(self, tool: ParallelJawTool, T_part_tcp: NDArray[np.float64], w: float) -> bool:
        """Whether the jaws open round the part, or closed on it (pads then touch
        it, so they are left out), meet the part at grasp ``T_part_tcp``."""
        T_part_flange = T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
        opened = tool.with_opening(tool.approach_width_m(w))
        closed = [s for s in tool.with_opening(w).collision_shapes() if "pad" not in s.name]
        for shape in list(opened.collision_shapes()) + closed:
            box = coal.Box(*(2.0 * np.asarray(shape.half_extents_m, dtype=float)))
            T = T_part_flange @ shape.T_flange_shape
            self.res.clear()
            if coal.collide(self.model, coal.Transform3s(), box, transform3s(T), self.req,
                            self.res):  # fmt: skip
                return True
        return False


class _Clearance:
    """The fingers and palm against the other parts present and the floor."""

    def __init__(
        self, part: Part, assembly: Assembly, present: tuple[str, ...] | None, gap: float
    ) -> None:
        others = [
            p
            for p in assembly.parts
            if p.name != part.name and (present is None or p.name in present)
        ]
        self.part = part
        self.gap = gap
        self.names = [p.name for p in others]
        self.models = [bvh(p.mesh) for p in others]
        self.poses = [transform3s(p.T_world_part) for p in others]
        self.bounds = np.array([p.bounds for p in others]).reshape(-1, 2, 3)
        self.req, self.res = coal.CollisionRequest(), coal.CollisionResult()

    def blockers(
        self, tool: ParallelJawTool, T_part_tcp: NDArray[np.float64], w: float
    ) -> set[str]:
        T_part_flange = T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
        hits: set[str] = set()
        # Neighbours and floor: every finger over its travel, closed to open.
        T_world_flange = self.part.T_world_part @ T_part_flange
        for shape in tool.for_grip(w).collision_shapes():
            T = T_world_flange @ shape.T_flange_shape
            h = np.asarray(shape.half_extents_m)
            low = T[2, 3] - float(np.abs(T[2, :3]) @ h)
            if low < self.gap:
                hits.add("the floor")
            r = float(np.linalg.norm(h))
            near = np.all(
                (self.bounds[:, 0] <= T[:3, 3] + r + self.gap)
                & (self.bounds[:, 1] >= T[:3, 3] - r - self.gap),
                axis=1,
            )
            for k in np.flatnonzero(near).tolist():
                if self._collides(self.models[k], self.poses[k], shape, T_world_flange, self.gap):
                    hits.add(repr(self.names[k]))
        return hits

    def _collides(
        self, model: coal.BVHModelOBBRSS, tf: coal.Transform3s, shape, T_frame_flange, gap: float
    ) -> bool:
        box = coal.Box(*(2.0 * np.asarray(shape.half_extents_m, dtype=float)))
        T = T_frame_flange @ shape.T_flange_shape
        self.req.security_margin = gap
        self.res.clear()
        return bool(coal.collide(model, tf, box, transform3s(T), self.req, self.res))
