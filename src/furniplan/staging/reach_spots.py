"""Where around an arm a staged part's grasp point may lie: the spots within its
reach, best first; and why a part lying grasp face up would hold its grasp point too
high for the arm, or leave its fingertips no room above the floor."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import NoPlanPossible
from furniplan.geometry.part import Part
from furniplan.grasps.grasp import Grasp
from furniplan.staging.staged_rest import resting_rotation
from furniplan.staging.staging_limits import StagingLimits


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
    tip = "" if limits.jaws is not None else tip_problem(tcp_z, limits)
    if tip:
        return tip
    out_of_reach = radius_in_reach(T_world_base, tcp_z, limits) < limits.min_radius_m
    return too_high(tcp_z, limits) if out_of_reach else None


def tip_problem(tcp_z: float, limits: StagingLimits) -> str:
    """Why the fingertips would not clear the floor grasping the lying part; "" when they do."""
    tip = tcp_z - limits.tip_below_tcp_m
    if limits.tip_below_tcp_m <= 0.0 or tip >= limits.tip_clearance_m:
        return ""
    return (
        f"lying grasp side up, its grasp centre is {tcp_z * 1e3:.0f} mm above the floor and "
        f"the fingertips reach {limits.tip_below_tcp_m * 1e3:.0f} mm below it: no room for "
        f"the fingers on the table (they need {limits.tip_clearance_m * 1e3:.0f} mm)"
    )


def radius_in_reach(
    T_world_base: NDArray[np.float64], tcp_z: float, limits: StagingLimits
) -> float:
    """How far from the shoulder, horizontally, a grasp point at height ``tcp_z`` may
    lie for the arm to reach it from above."""
    shoulder = T_world_base[:3, 3] + limits.shoulder_height_m * T_world_base[:3, 2]
    reach = limits.reach_m - limits.reach_margin_m
    dz = tcp_z + limits.tool_length_m - shoulder[2]
    return math.sqrt(max(reach**2 - dz**2, 0.0))


def too_high(tcp_z: float, limits: StagingLimits) -> str:
    return (
        f"its grasp point would be {tcp_z:.2f} m above the floor, out of reach "
        f"({limits.reach_m:.2f} m from the shoulder, flange {limits.tool_length_m:.2f} m "
        "above the grasp)"
    )


def spots_in_reach(
    T_world_base: NDArray[np.float64],
    tcp_z: float,
    centre: NDArray[np.float64],
    limits: StagingLimits,
    step: float,
) -> tuple[NDArray[np.float64], float]:
    """(n, 2) grasp-point positions within reach, best first; and the largest radius."""
    shoulder = T_world_base[:3, 3] + limits.shoulder_height_m * T_world_base[:3, 2]
    rho_max = radius_in_reach(T_world_base, tcp_z, limits)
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
