"""Staging: where each part waits on the floor before its arm picks it up.

A staged part lies on the floor (z = 0), turned so that the face of its grasp
points straight up (the tool comes down along -z), resting stably on the face
beneath: it must be tilted ``Tolerances.staged_tip_rad`` (10°) before it falls
(``resting.py``); a part the bare floor would hold only balanced stands in a rack
of two low walls when one keeps it steady (``rack.py``), the rack's walls part of
its footprint. It lies beside the arm that will place it, outside the assembly's
footprint, within that arm's reach, clear of the arm bases, of the other
staged parts and (optionally) of the parts' finishing paths.

Footprints are the convex hulls of the parts seen from above. A footprint
translated by ``t`` keeps a distance ``c`` from a convex obstacle exactly when
``t`` keeps ``c`` from the Minkowski difference obstacle − footprint, so one
polygon per yaw and obstacle tests every candidate position at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline, phase_clock
from furniplan.errors import ConfigError, NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.geometry.planar import hull2d, rot_z, rot_z3
from furniplan.grasps.grasp import Grasp
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.staging.clearance import keep_clear, rim
from furniplan.staging.staged_rest import lying_vertices, resting_rotation
from furniplan.staging.staging_failure import StagingFailed
from furniplan.staging.staging_limits import StagingFloor, StagingLimits

# Candidate spots tested together (all turns of each), best first: the first batch
# small, as the best spots are often free; each next one twice as large, up to the
# cap, so a crowded floor costs a few array passes, not one per 128 spots.
_FIRST_BATCH, _MAX_BATCH = 128, 4096


@phase_clock.timed("staging")
def stage_parts(
    assembly: Assembly,
    order: Sequence[str],
    arms_for_parts: Mapping[str, str],
    grasps: Mapping[str, Grasp],
    floor: StagingFloor,
    disassembly: DisassemblyPlan | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Staging poses ``T_world_part`` (4, 4) for the parts in ``order``, on ``floor``.

    order: the parts to stage, first placed first; earlier parts get the
        better spots.
    arms_for_parts: part → the arm that places it; grasps: part → its grasp.
    disassembly: when given, footprints also keep ``floor.clearance_m`` from every
        part's finishing path where that path comes down to the staged part's
        height.

    Raises ``ConfigError`` for inconsistent inputs and ``StagingFailed`` (a
    ``NoPlanPossible`` with the part and its arm) naming the part and the numbers
    when a part cannot lie grasp face up or finds no free spot.
    """
    bases = {arm: np.asarray(T, dtype=float) for arm, T in floor.bases.items()}
    _check_inputs(assembly, order, arms_for_parts, grasps, bases)
    area = hull2d(np.vstack([p.world_mesh.vertices[:, :2] for p in assembly.parts]))
    staged: dict[str, NDArray[np.float64]] = {}
    footprints: dict[str, NDArray[np.float64]] = {}
    memo = {} if floor.memo is None else floor.memo
    key = b""
    for name in order:
        deadline.check(f"{len(staged)} of {len(order)} parts staged")
        arm, grasp = arms_for_parts[name], grasps[name]
        key += f"{name!r} {arm!r} {grasp.width_m!r}".encode() + grasp.T_part_tcp.tobytes()
        known = memo.get(key)
        if known is None:
            try:
                known = _stage_one(assembly, name, (arm, grasp), (area, footprints), floor,
                                   disassembly)  # fmt: skip
            except StagingFailed as err:
                known = err
            memo[key] = known
        if isinstance(known, StagingFailed):
            raise known
        assert isinstance(known, tuple)
        staged[name], footprints[name] = known
    return staged


def _stage_one(
    assembly: Assembly,
    name: str,
    pick: tuple[str, Grasp],
    around: tuple[NDArray[np.float64], Mapping[str, NDArray[np.float64]]],
    floor: StagingFloor,
    disassembly: DisassemblyPlan | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Part ``name``'s staging pose (4, 4) for ``pick`` (its arm and grasp) and its
    footprint (n, 2), clear of ``around``: the assembly's footprint and those of the
    parts staged before it."""
    area, footprints = around
    arm, grasp = pick
    bases = {a: np.asarray(T, dtype=float) for a, T in floor.bases.items()}
    centre = assembly.volume_centroid()[:2]
    gap = floor.clearance_m
    part = assembly.part(name)
    lim = floor.limits_of(arm)
    try:
        R_rest = resting_rotation(part, grasp, lim)
    except NoPlanPossible as err:
        raise StagingFailed(name, arm, err.reason) from None
    lying = _Lying(part, arm, grasp, R_rest, lying_vertices(part, grasp, R_rest, lim))
    height = float(np.ptp(lying.vertices[:, 2]))
    obstacles = [("the assembly area", area, gap)]
    obstacles += [(f"staged part {n!r}", fp, gap) for n, fp in footprints.items()]
    obstacles += [(f"the obstacle {n!r}", poly, gap) for n, poly in floor.fixed]
    obstacles += [
        (f"the base of arm {a!r}", T[None, :2, 3], lim.base_keepout_m) for a, T in bases.items()
    ]
    if disassembly is not None:
        obstacles += _path_obstacles(assembly, disassembly, name, height + gap, gap)
    T = _place(lying, bases[arm], centre, obstacles, floor)
    world = part.mesh.vertices @ T[:3, :3].T + T[:3, 3]
    if len(lying.vertices) > len(part.mesh.vertices):
        # The rack's walls, after the part's vertices, stand where the part does.
        walls = lying.vertices[len(part.mesh.vertices) :]
        world = np.vstack([world, walls @ (T[:3, :3] @ R_rest.T).T + T[:3, 3]])
    return T, hull2d(world[:, :2])


@dataclass(frozen=True)
class _Lying:
    """A part to stage, as it lies: the arm and grasp that pick it, the rotation laying
    it on the floor and its vertices so turned (part frame)."""

    part: Part
    arm: str
    grasp: Grasp
    R_rest: NDArray[np.float64]
    vertices: NDArray[np.float64]


def _place(
    lying: _Lying,
    T_world_base: NDArray[np.float64],
    centre: NDArray[np.float64],
    obstacles: list[tuple[str, NDArray[np.float64], float]],
    floor: StagingFloor,
) -> NDArray[np.float64]:
    """The best free staging pose for one part, or ``StagingFailed`` saying why not."""
    part, arm, grasp, R_rest = lying.part, lying.arm, lying.grasp, lying.R_rest
    limits, yaw_steps, regions = floor.limits_of(arm), floor.yaw_steps, floor.regions
    z_lift = float(-lying.vertices[:, 2].min())
    grasp_lying = R_rest @ grasp.T_part_tcp[:3, 3]
    tcp_z = float(grasp_lying[2]) + z_lift
    label = f"part {part.name!r} for arm {arm!r}"
    tip = "" if limits.jaws is not None else _tip_problem(tcp_z, limits)
    if tip:
        raise StagingFailed(part.name, arm, f"cannot stage {label}: {tip}")
    spots, rho_max = _spots(T_world_base, tcp_z, centre, limits, floor.grid_step_m)
    footprint = hull2d(lying.vertices[:, :2])
    fp_size = np.sort(np.ptp(footprint, axis=0))[::-1]
    if len(spots) == 0:
        raise StagingFailed(part.name, arm, f"cannot stage {label}: {_too_high(tcp_z, limits)}")
    yaws = 2.0 * math.pi * np.arange(yaw_steps) / yaw_steps
    turned = [(rot_z(y), footprint @ rot_z(y).T) for y in yaws]
    # Minkowski differences, one per yaw and obstacle, made when first needed.
    shapes: dict[tuple[int, int], NDArray[np.float64]] = {}
    blocked = dict.fromkeys((what for what, _, _ in obstacles), 0)
    if regions:
        blocked = {"the staging regions": 0} | blocked
    boxes = np.array(regions, dtype=float).reshape(-1, 4)
    # Centres and radii: a spot far from an obstacle is clear of it (``clearance``).
    rims, fp_rims = [rim(poly) for _, poly, _ in obstacles], [rim(fp) for _, fp in turned]
    refused = 0
    # Spots are sorted best first; test them a batch at a time and stop at the first fit.
    for lo, hi in _batches(len(spots)):
        deadline.check(f"staging {label}: {lo} of {len(spots)} floor spots tried")
        batch = spots[lo:hi]
        # ok[k, i]: footprint turned by yaw k, grasp point on spot i, keeps clear of everything.
        ok = np.ones((yaw_steps, len(batch)), dtype=bool)
        for k, (Rz, fp) in enumerate(turned):
            t = batch - Rz @ grasp_lying[:2]
            if regions:
                inside = _within_regions(t, fp, boxes)
                blocked["the staging regions"] += int(np.count_nonzero(~inside))
                ok[k] &= inside
            keep_clear(ok[k], t, (k, fp), obstacles, (rims, fp_rims[k]), (shapes, blocked))
        for i in np.flatnonzero(ok.any(axis=0)):
            for j in np.flatnonzero(ok[:, i]):
                T = np.eye(4)
                T[:3, :3] = rot_z3(float(yaws[j])) @ R_rest
                T[:2, 3] = batch[i] - turned[j][0] @ grasp_lying[:2]
                T[2, 3] = z_lift
                if _accepted(floor, arm, (part.name, grasp), T):
                    return T
                refused += 1
                deadline.check(f"staging {label}: {refused} free spots refused by the reach test")
    tried = yaw_steps * len(spots)
    stops = ", ".join(f"{what} {n}" for what, n in blocked.items() if n)
    a0, a1 = _area_bounds(obstacles[0][1])
    raise StagingFailed(
        part.name,
        arm,
        f"cannot stage {label}: no free floor spot. Footprint {fp_size[0]:.2f} × "
        f"{fp_size[1]:.2f} m; its grasp point must lie {limits.min_radius_m:.2f}–{rho_max:.2f} m "
        f"from the arm's base axis and the footprint {obstacles[0][2]:.2f} m from the assembly "
        f"footprint (x {a0[0]:.2f}..{a1[0]:.2f}, y {a0[1]:.2f}..{a1[1]:.2f} m) and from the "
        f"parts staged before. Of {tried} spot × turn combinations, blocked first by: {stops}"
        + (
            f"; {refused} free ones refused by the reach test or in the way of an arm at rest"
            if refused
            else ""
        ),
    )


def _accepted(
    floor: StagingFloor, arm: str, pick: tuple[str, Grasp], T: NDArray[np.float64]
) -> bool:
    """Whether the floor's exact tests accept part ``pick[0]`` staged at ``T`` (4, 4)
    for ``arm`` with grasp ``pick[1]``: the arm picks it up there, and it keeps clear
    of the arms at rest."""
    name, grasp = pick
    if floor.reachable is not None and not floor.reachable(arm, T @ grasp.T_part_tcp, grasp):
        return False
    return floor.clear is None or floor.clear(name, T)


def _within_regions(
    t: NDArray[np.float64], footprint: NDArray[np.float64], boxes: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether ``footprint`` moved by each of ``t`` (n, 2) lies within one of the
    staging regions ``boxes`` (m, 4: x0, y0, x1, y1)."""
    lo, hi = (t + footprint.min(axis=0))[:, None], (t + footprint.max(axis=0))[:, None]
    fits = (lo >= boxes[None, :, :2]) & (hi <= boxes[None, :, 2:])
    return np.asarray(fits.all(axis=2).any(axis=1))


def _batches(n: int) -> list[tuple[int, int]]:
    """Consecutive (start, end) ranges over ``n`` spots, doubling in size."""
    out, lo, size = [], 0, _FIRST_BATCH
    while lo < n:
        out.append((lo, min(lo + size, n)))
        lo, size = lo + size, min(2 * size, _MAX_BATCH)
    return out


def staging_height_problem(
    part: Part, grasp: Grasp, T_world_base: NDArray[np.float64], limits: StagingLimits
) -> str | None:
    """Why ``part`` cannot be staged for the arm at ``T_world_base`` with ``grasp``
    whatever the spot: it cannot lie grasp face up, or its grasp point would lie too
    high for the arm to reach; None when neither."""
    try:
        R_rest = resting_rotation(part, grasp, limits)
    except NoPlanPossible as e:
        return e.reason
    lying = part.mesh.vertices @ R_rest.T
    tcp_z = float((R_rest @ grasp.T_part_tcp[:3, 3])[2] - lying[:, 2].min())
    tip = "" if limits.jaws is not None else _tip_problem(tcp_z, limits)
    if tip:
        return tip
    too_high = _radius_in_reach(T_world_base, tcp_z, limits) < limits.min_radius_m
    return _too_high(tcp_z, limits) if too_high else None


def _tip_problem(tcp_z: float, limits: StagingLimits) -> str:
    """Why the fingertips would not clear the floor grasping the lying part; "" when they do."""
    tip = tcp_z - limits.tip_below_tcp_m
    if limits.tip_below_tcp_m <= 0.0 or tip >= limits.tip_clearance_m:
        return ""
    return (
        f"lying grasp side up, its grasp centre is {tcp_z * 1e3:.0f} mm above the floor and "
        f"the fingertips reach {limits.tip_below_tcp_m * 1e3:.0f} mm below it: no room for "
        f"the fingers on the table (they need {limits.tip_clearance_m * 1e3:.0f} mm)"
    )


def _radius_in_reach(
    T_world_base: NDArray[np.float64], tcp_z: float, limits: StagingLimits
) -> float:
    """How far from the shoulder, horizontally, a grasp point at height ``tcp_z`` may
    lie for the arm to reach it from above."""
    shoulder = T_world_base[:3, 3] + limits.shoulder_height_m * T_world_base[:3, 2]
    reach = limits.reach_m - limits.reach_margin_m
    dz = tcp_z + limits.tool_length_m - shoulder[2]
    return math.sqrt(max(reach**2 - dz**2, 0.0))


def _too_high(tcp_z: float, limits: StagingLimits) -> str:
    return (
        f"its grasp point would be {tcp_z:.2f} m above the floor, out of reach "
        f"({limits.reach_m:.2f} m from the shoulder, flange {limits.tool_length_m:.2f} m "
        "above the grasp)"
    )


def _spots(
    T_world_base: NDArray[np.float64],
    tcp_z: float,
    centre: NDArray[np.float64],
    limits: StagingLimits,
    step: float,
) -> tuple[NDArray[np.float64], float]:
    """(n, 2) grasp-point positions within reach, best first; and the largest radius."""
    shoulder = T_world_base[:3, 3] + limits.shoulder_height_m * T_world_base[:3, 2]
    rho_max = _radius_in_reach(T_world_base, tcp_z, limits)
    if rho_max < limits.min_radius_m:
        return np.zeros((0, 2)), rho_max
    base = T_world_base[:2, 3]
    n = int(math.ceil(rho_max / step))
    g = np.arange(-n, n + 1) * step
    xy = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    # Horizontal distance from the shoulder, which may sit off the base axis if tilted.
    rel = xy + base - shoulder[:2]
    rho = np.linalg.norm(xy, axis=1)
    keep = (rho >= limits.min_radius_m) & (np.linalg.norm(rel, axis=1) <= rho_max)
    xy, rho = xy[keep], rho[keep]
    away = base - centre
    away = away / max(float(np.linalg.norm(away)), 1e-9)
    angle = np.arccos(np.clip(xy @ away / np.maximum(rho, 1e-12), -1.0, 1.0))
    cost = np.abs(rho - limits.preferred_radius_m) + 0.1 * angle
    order = np.lexsort((xy[:, 1], xy[:, 0], cost))
    return xy[order] + base, rho_max


def _path_obstacles(
    assembly: Assembly, plan: DisassemblyPlan, name: str, below_m: float, gap: float
) -> list[tuple[str, NDArray[np.float64], float]]:
    """Footprints of the other parts along their finishing paths where they come lower
    than ``below_m``; the path's last pose (home, inside the assembly) is covered by the
    assembly area.
    """
    out = []
    for path in plan.paths:
        if path.part == name:
            continue
        verts = assembly.part(path.part).mesh.vertices
        for T in path.poses[1:]:
            world = verts @ T[:3, :3].T + T[:3, 3]
            if world[:, 2].min() < below_m:
                out.append((f"the finishing path of {path.part!r}", hull2d(world[:, :2]), gap))
    return out


def _check_inputs(
    assembly: Assembly,
    order: Sequence[str],
    arms_for_parts: Mapping[str, str],
    grasps: Mapping[str, Grasp],
    workcell_bases: Mapping[str, NDArray[np.float64]],
) -> None:
    names = set(assembly.names)
    for name in order:
        if name not in names:
            raise ConfigError(
                f"staging: no part named {name!r}; parts are: {', '.join(assembly.names)}"
            )
        if name not in arms_for_parts:
            raise ConfigError(f"staging: part {name!r} has no arm assigned")
        if name not in grasps:
            raise ConfigError(f"staging: part {name!r} has no grasp")
        if arms_for_parts[name] not in workcell_bases:
            raise ConfigError(
                f"staging: part {name!r} is assigned to arm {arms_for_parts[name]!r}; "
                f"the arms are: {', '.join(workcell_bases)}"
            )
    if len(set(order)) != len(order):
        raise ConfigError(f"staging: a part appears twice in the order {list(order)}")


def _area_bounds(poly: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return poly.min(axis=0), poly.max(axis=0)
