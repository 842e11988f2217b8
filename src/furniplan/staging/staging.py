"""Staging: where each part waits on the floor before its arm picks it up.

A staged part lies on the floor (z = 0), turned so that the face of its grasp
points straight up (the tool comes down along -z), resting stably on the face
beneath: it must be tilted ``Tolerances.staged_tip_rad`` (10°) before it falls
(``resting.py``); a part the bare floor would hold only balanced stands in a rack
of two low walls when one keeps it steady (``rack.py``), the rack's walls part of
its footprint. It lies beside the arm that will place it, outside the assembly's
footprint, within that arm's reach, clear of the arm bases, of the other
staged parts and (optionally) of the parts' finishing paths; wholly within a
staging region, or on a table with none given, on its top. A part too big for the
table top may overhang its edge, its centre of mass and the grasp point the tool
presses on kept ``support.OVERHANG_INSET_M`` inside it.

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
from furniplan.staging.reach_spots import spots_in_reach, tip_problem, too_high
from furniplan.staging.staged_rest import lying_vertices, resting_rotation
from furniplan.staging.staging_failure import StagingFailed
from furniplan.staging.staging_limits import StagingFloor
from furniplan.staging.support import Support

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
    """The best free staging pose for one part, or ``StagingFailed`` saying why not:
    wholly within a staging region (on a table, its top) if it fits there; else, on a
    table with no regions given, overhanging the table's edge (``Support``)."""
    arm, limits = lying.arm, floor.limits_of(lying.arm)
    label = f"part {lying.part.name!r} for arm {arm!r}"
    z_lift = float(-lying.vertices[:, 2].min())
    tcp_z = float((lying.R_rest @ lying.grasp.T_part_tcp[:3, 3])[2]) + z_lift
    tip = "" if limits.jaws is not None else tip_problem(tcp_z, limits)
    if tip:
        raise StagingFailed(lying.part.name, arm, f"cannot stage {label}: {tip}")
    reach = spots_in_reach(T_world_base, tcp_z, centre, limits, floor.grid_step_m)
    if len(reach[0]) == 0:
        raise StagingFailed(
            lying.part.name, arm, f"cannot stage {label}: {too_high(tcp_z, limits)}"
        )
    regions = floor.regions or (() if floor.table is None else (floor.table,))
    wholly = Support(np.array(regions, dtype=float).reshape(-1, 4))
    # The Minkowski differences, by (yaw, obstacle), and the exact tests' verdicts, by
    # pose: the second search meets the first's again.
    kept: tuple[dict[tuple[int, int], NDArray[np.float64]], dict[bytes, bool]] = ({}, {})
    try:
        return _search(lying, reach, obstacles, floor, wholly, kept)
    except StagingFailed:
        # A rack's walls stand on the table: they never overhang it.
        racked = len(lying.vertices) > len(lying.part.mesh.vertices)
        if floor.regions or floor.table is None or racked:
            raise
    overhanging = wholly.overhanging(z_lift, limits.min_tip_deg)
    return _search(lying, reach, obstacles, floor, overhanging, kept)


def _search(
    lying: _Lying,
    reach: tuple[NDArray[np.float64], float],
    obstacles: list[tuple[str, NDArray[np.float64], float]],
    floor: StagingFloor,
    support: Support,
    kept: tuple[dict[tuple[int, int], NDArray[np.float64]], dict[bytes, bool]],
) -> NDArray[np.float64]:
    """The best staging pose resting on ``support``, free of ``obstacles`` and accepted
    by the floor's exact tests; or ``StagingFailed`` with the counts of what blocked.
    reach: the grasp point's spots within reach (n, 2), best first, and their largest
    radius; kept: the Minkowski differences by (yaw, obstacle), made when first
    needed, and the exact tests' verdicts by pose."""
    spots, rho_max = reach
    shapes, tested = kept
    part, arm, grasp, R_rest = lying.part, lying.arm, lying.grasp, lying.R_rest
    limits, yaw_steps = floor.limits_of(arm), floor.yaw_steps
    z_lift = float(-lying.vertices[:, 2].min())
    grasp_lying = R_rest @ grasp.T_part_tcp[:3, 3]
    label = f"part {part.name!r} for arm {arm!r}"
    footprint = hull2d(lying.vertices[:, :2])
    fp_size = np.sort(np.ptp(footprint, axis=0))[::-1]
    yaws = 2.0 * math.pi * np.arange(yaw_steps) / yaw_steps
    turned = [(rot_z(y), footprint @ rot_z(y).T) for y in yaws]
    resting = "the staging regions" if floor.regions else "the table top"
    blocked = dict.fromkeys((what for what, _, _ in obstacles), 0)
    if len(support.boxes):
        blocked = {resting: 0} | blocked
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
            if len(support.boxes):
                inside = support.holds(t, batch, fp)
                blocked[resting] += int(np.count_nonzero(~inside))
                ok[k] &= inside
            keep_clear(ok[k], t, (k, fp), obstacles, (rims, fp_rims[k]), (shapes, blocked))
        for i in np.flatnonzero(ok.any(axis=0)):
            for j in np.flatnonzero(ok[:, i]):
                T = np.eye(4)
                T[:3, :3] = rot_z3(float(yaws[j])) @ R_rest
                T[:2, 3] = batch[i] - turned[j][0] @ grasp_lying[:2]
                T[2, 3] = z_lift
                key = T.tobytes()
                if key not in tested:
                    tested[key] = _accepted(floor, arm, (part.name, grasp), T)
                if tested[key]:
                    return T
                refused += 1
                deadline.check(f"staging {label}: {refused} free spots refused by the reach test")
    radii = (limits.min_radius_m, rho_max)
    counts = (yaw_steps * len(spots), blocked, refused)
    raise StagingFailed(
        part.name, arm, _no_spot(label, fp_size, radii, obstacles[0], support, counts)
    )


def _no_spot(
    label: str,
    fp_size: NDArray[np.float64],
    reach: tuple[float, float],
    area: tuple[str, NDArray[np.float64], float],
    support: Support,
    counts: tuple[int, dict[str, int], int],
) -> str:
    """Why no spot takes the part ``label``: its footprint's size (2,), the grasp
    point's radii from the base axis, the assembly area (name, polygon, gap), what it
    rests on, and the counts (spot × turn combinations, those each obstacle blocked
    first, free ones the exact tests refused)."""
    tried, blocked, refused = counts
    stops = ", ".join(f"{what} {n}" for what, n in blocked.items() if n)
    a0, a1 = _area_bounds(area[1])
    overhang = (
        ""
        if support.inset is None
        else f" It may overhang the table's edge, its centre of mass and grasp point "
        f"{support.inset:.2f} m inside it."
    )
    return (
        f"cannot stage {label}: no free floor spot. Footprint {fp_size[0]:.2f} × "
        f"{fp_size[1]:.2f} m; its grasp point must lie {reach[0]:.2f}–{reach[1]:.2f} m "
        f"from the arm's base axis and the footprint {area[2]:.2f} m from the assembly "
        f"footprint (x {a0[0]:.2f}..{a1[0]:.2f}, y {a0[1]:.2f}..{a1[1]:.2f} m) and from the "
        f"parts staged before.{overhang} Of {tried} spot × turn combinations, blocked first by: "
        f"{stops}"
        + (
            f"; {refused} free ones refused by the reach test or in the way of an arm at rest"
            if refused
            else ""
        )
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


def _batches(n: int) -> list[tuple[int, int]]:
    """Consecutive (start, end) ranges over ``n`` spots, doubling in size."""
    out, lo, size = [], 0, _FIRST_BATCH
    while lo < n:
        out.append((lo, min(lo + size, n)))
        lo, size = lo + size, min(2 * size, _MAX_BATCH)
    return out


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
