"""The two-arm checker's collision replay: every sample of the plan, vectorised.

Forward kinematics, shape poses, part poses and the bounding-sphere tests that
rule pairs out are computed for a chunk of samples at once with numpy; coal
decides every pair the spheres cannot rule out, at the sample where it is
close. The checks and their order are those of a plain loop over the samples
(floor, self, arm against arm, arm against part, carried part against part),
so the problems reported are the same.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.plan import Segment

_CHUNK = 2048
_NEAR_M = 0.06
"""The margin past the bounding spheres within which an arm shape is tested against a part."""


@dataclass(frozen=True)
class Shape:
    """One arm shape over a chunk: its coal geometry, the same slimmed by the
    penetration tolerated, its bounding radius about ``c``, and its poses."""

    name: str
    geom: coal.CollisionGeometry
    slim: coal.CollisionGeometry
    extent: float
    R: NDArray[np.float64]  # (n, 3, 3)
    c: NDArray[np.float64]  # (n, 3)

    def pose(self, i: int) -> coal.Transform3s:
        return _pose(self.R[i], self.c[i])

    def lowest(self) -> NDArray[np.float64]:
        """(n,) the lowest z of the shape at each sample."""
        if isinstance(self.geom, coal.Box):
            return self.c[:, 2] - np.abs(self.R[:, 2, :]) @ np.asarray(self.geom.halfSide)
        if isinstance(self.geom, coal.Cylinder):
            tilt = np.sqrt(np.maximum(0.0, 1.0 - self.R[:, 2, 2] ** 2))
            return (
                self.c[:, 2] - self.geom.halfLength * np.abs(self.R[:, 2, 2])
                - self.geom.radius * tilt
            )  # fmt: skip
        return self.c[:, 2] - self.geom.halfLength * np.abs(self.R[:, 2, 2]) - self.geom.radius


def q_along(segs: list[Segment], t: NDArray[np.float64], home: NDArray[np.float64]):
    """(n, 6) configurations at times t: interpolated in the first segment that holds
    t, else the last configuration of the latest segment ended, else ``home``."""
    q = np.tile(home, (len(t), 1))
    done = np.zeros(len(t), dtype=bool)
    for s in segs:
        inside = (t >= s.start_s) & (t <= s.end_s) & ~done
        if inside.any():
            q[inside] = np.stack([np.interp(t[inside], s.times, s.q[:, j]) for j in range(6)], 1)
            done |= inside
    for s in segs:
        q[~done & (t > s.end_s)] = s.q[-1]
    return q


def kind_along(segs: list[Segment], t: NDArray[np.float64]) -> NDArray[np.object_]:
    """(n,) the kind of the segment running at each time (the later one at a boundary)."""
    kind = np.full(len(t), None, dtype=object)
    for s in segs:
        kind[(t >= s.start_s) & (t <= s.end_s)] = s.kind
    return kind


def capsule_shape(name, p0, p1, r: float, margin_m: float, flat: bool = False) -> Shape:
    """A capsule from p0 to p1 (n, 3) of radius r, z along its axis; a cylinder with
    flat ends there when ``flat`` (a suction cup, which ends at its face)."""
    axis = p1 - p0
    length = np.linalg.norm(axis, axis=1)
    if np.ptp(length) > 1e-6:
        raise AssertionError(f"capsule {name} changes length along the plan")
    zz = axis / np.maximum(length, 1e-12)[:, None]
    helper = np.where((np.abs(zz[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    xx = np.cross(helper, zz)
    xx /= np.linalg.norm(xx, axis=1)[:, None]
    R = np.stack([xx, np.cross(zz, xx), zz], axis=2)
    L = max(float(length[0]), 1e-6)
    if flat:
        geom = coal.Cylinder(r, L)
        slim = coal.Cylinder(max(r - margin_m, 1e-4), max(L - 2 * margin_m, 1e-4))
        return Shape(name, geom, slim, float(np.hypot(0.5 * L, r)), R, 0.5 * (p0 + p1))
    geom = coal.Capsule(r, L)
    slim = coal.Capsule(max(r - margin_m, 1e-4), L)
    return Shape(name, geom, slim, 0.5 * L + r, R, 0.5 * (p0 + p1))


def box_shape(name, half, F: NDArray[np.float64], centre: NDArray, margin_m: float) -> Shape:
    """A box of half extents ``half`` centred at ``centre`` (n, 3) in the flange frames F."""
    geom = coal.Box(*(2 * half))
    slim = coal.Box(*np.maximum(2 * half - 2 * margin_m, 1e-4))
    c = np.einsum("nij,nj->ni", F[:, :3, :3], centre) + F[:, :3, 3]
    return Shape(name, geom, slim, float(np.linalg.norm(half)), F[:, :3, :3], c)


def _apart(a: Shape, b: Shape) -> NDArray[np.bool_]:
    """(n,) where the two shapes' bounding spheres do not meet: surely no contact."""
    return np.linalg.norm(a.c - b.c, axis=1) > a.extent + b.extent


@dataclass(frozen=True)
class PartTrack:
    """A part over a chunk: its poses (n, 4, 4) and the arm holding it ('' for none)."""

    T: NDArray[np.float64]
    holder: NDArray[np.object_]


@dataclass(frozen=True)
class CollisionScene:
    """The plan as the collision replay asks for it.

    scene_of(t): each arm's shapes over a chunk of times (the four arm stretches
    first, then the tool's) and every part's track; touching(part, arm, t): where
    the arm's cup or pads may touch the part; carrying(arm, t): where the arm's
    segment is a lift or a carry; bvhs, radius: each part's mesh (in its own frame)
    and the radius about its origin that holds it."""

    scene_of: Callable[[NDArray[np.float64]], tuple[dict[str, list[Shape]], dict[str, PartTrack]]]
    touching: Callable[[str, str, NDArray[np.float64]], NDArray[np.bool_]]
    carrying: Callable[[str, NDArray[np.float64]], NDArray[np.bool_]]
    bvhs: dict[str, coal.BVHModelOBBRSS]
    radius: dict[str, float]


def replay_collisions(
    t: NDArray[np.float64],
    scene: CollisionScene,
    collision_m: float,
    report: Callable[[str, float], None],
) -> None:
    """Check every sample time in t, in order, reporting through ``report(what, t)``;
    collision_m: the penetration tolerated."""
    for lo in range(0, len(t), _CHUNK):
        _replay_chunk(t[lo : lo + _CHUNK], scene, collision_m, report)


def _replay_chunk(t, scene: CollisionScene, collision_m, report):
    shapes, parts = scene.scene_of(t)
    arms = list(shapes)
    n = len(t)
    floor = {a: [s.lowest() < -collision_m for s in shapes[a]] for a in arms}
    self_near = {a: [~_apart(shapes[a][0], shapes[a][k]) for k in range(4, len(shapes[a]))]
                 for a in arms}  # fmt: skip
    pairs = []
    if len(arms) == 2:
        pairs = [(s1, s2, ~_apart(s1, s2)) for s1 in shapes[arms[0]] for s2 in shapes[arms[1]]]
    centre = {p: tr.T[:, :3, 3] for p, tr in parts.items()}
    radius = scene.radius
    arm_part = {}
    for p, tr in parts.items():
        for a in arms:
            may_touch = scene.touching(p, a, t) | (tr.holder == a)
            for k, s in enumerate(shapes[a]):
                near = np.linalg.norm(s.c - centre[p], axis=1) <= radius[p] + s.extent + _NEAR_M
                if s.name == "cup" or s.name.startswith("pad"):
                    near &= ~may_touch
                arm_part[(p, a, k)] = near
    part_part = {}
    for p, tr in parts.items():
        held = np.zeros(n, dtype=bool)
        for a in arms:
            held |= (tr.holder == a) & scene.carrying(a, t)
        for o in parts:
            if o != p:
                gap = np.linalg.norm(centre[o] - centre[p], axis=1)
                part_part[(p, o)] = held & (gap <= radius[p] + radius[o])
    flags = [f for a in arms for f in floor[a] + self_near[a]] + [f for *_, f in pairs]
    attention = np.logical_or.reduce(flags + list(arm_part.values()) + list(part_part.values()))
    chunk = _Chunk(shapes, parts, _Near(floor, self_near, pairs, arm_part, part_part))
    for i in np.flatnonzero(attention):
        _check_sample(i, float(t[i]), chunk, scene.bvhs, collision_m, report)


@dataclass(frozen=True)
class _Chunk:
    """A chunk of samples: each arm's shapes and each part's track over it, and where
    the bounding spheres leave each check open."""

    shapes: dict[str, list[Shape]]
    parts: dict[str, PartTrack]
    near: _Near


@dataclass(frozen=True)
class _Near:
    """Per check, the (n,) samples where the bounding spheres cannot rule it out."""

    floor: dict
    self_near: dict
    pairs: list
    arm_part: dict
    part_part: dict


def _pose(R: NDArray[np.float64], c: NDArray[np.float64]) -> coal.Transform3s:
    return coal.Transform3s(np.ascontiguousarray(R), np.ascontiguousarray(c))


def _distance(a: Shape, b: Shape, i: int) -> float:
    return coal.distance(a.geom, a.pose(i), b.geom, b.pose(i), coal.DistanceRequest(),
                         coal.DistanceResult())  # fmt: skip


def _check_sample(i, ti, chunk: _Chunk, bvhs, collision_m, report) -> None:
    """The exact checks at sample i that the spheres left open, in the loop's order."""
    shapes, parts, near = chunk.shapes, chunk.parts, chunk.near
    req = coal.CollisionRequest()
    req.security_margin = -collision_m
    exact = coal.CollisionRequest()
    for a, arm in shapes.items():
        for s, low in zip(arm, near.floor[a], strict=True):
            if low[i]:
                report(f"arm {a} {s.name} below the floor", ti)
        for s, close in zip(arm[4:], near.self_near[a], strict=True):
            if close[i] and _distance(arm[0], s, i) < -collision_m:
                report(f"arm {a} self collision {arm[0].name}", ti)
    for s1, s2, close in near.pairs:
        if close[i] and coal.collide(s1.geom, s1.pose(i), s2.geom, s2.pose(i), req,
                                     coal.CollisionResult()):  # fmt: skip
            report("arm A and arm B collide", ti)
    ptf = {p: _pose(tr.T[i, :3, :3], tr.T[i, :3, 3]) for p, tr in parts.items()}
    for p in parts:
        for a, arm in shapes.items():
            for k, s in enumerate(arm):
                if near.arm_part[(p, a, k)][i] and coal.collide(
                    s.slim, s.pose(i), bvhs[p], ptf[p], exact, coal.CollisionResult()
                ):
                    report(f"arm {a} {s.name} hits part {p!r}", ti)
        for o in parts:
            if (
                o != p
                and near.part_part[(p, o)][i]
                and coal.collide(bvhs[p], ptf[p], bvhs[o], ptf[o], exact, coal.CollisionResult())
            ):
                report(f"part {p!r} hits part {o!r}", ti)
