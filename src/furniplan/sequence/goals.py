"""Removal goals: the paper's Alg. 2, and how far a straight move must go to clear.

Alg. 2: the goal of a part lies on the ray from the volume-weighted centroid of
all parts (Eq. 4) through the part's centroid, at the assembly's largest
dimension from the part's centroid; a goal below the floor is mirrored above it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly

_UP = np.array([0.0, 0.0, 1.0])


def goal_direction(
    part_centroid: NDArray[np.float64], assembly_centroid: NDArray[np.float64], eps_m: float = 1e-9
) -> NDArray[np.float64]:
    """(3,) unit vector from ``assembly_centroid`` to ``part_centroid`` (both (3,), metres).

    A part whose centroid coincides with the assembly's (within ``eps_m``) has
    no such ray; it goes straight up (+z).
    """
    v = np.asarray(part_centroid, dtype=float) - np.asarray(assembly_centroid, dtype=float)
    norm = float(np.linalg.norm(v))
    return _UP.copy() if norm <= eps_m else v / norm


def paper_goal(
    part_centroid: NDArray[np.float64],
    assembly_centroid: NDArray[np.float64],
    distance_m: float,
) -> NDArray[np.float64]:
    """(3,) goal position of a part's centroid (Alg. 2), metres.

    goal = part centroid + direction * distance, with z replaced by |z| when negative.
    """
    goal = np.asarray(part_centroid, dtype=float) + goal_direction(
        part_centroid, assembly_centroid
    ) * float(distance_m)
    goal[2] = abs(goal[2])
    return goal


def assembly_goal(assembly: Assembly, name: str) -> NDArray[np.float64]:
    """(3,) Alg. 2 goal of part ``name``: centroid of ALL parts, largest dimension as distance."""
    return paper_goal(
        assembly.part(name).centroid, assembly.volume_centroid(), assembly.largest_dimension_m
    )


def assembly_direction(assembly: Assembly, name: str) -> NDArray[np.float64]:
    """(3,) unit Alg. 2 direction of part ``name`` (before any mirroring)."""
    return goal_direction(assembly.part(name).centroid, assembly.volume_centroid())


def clearing_distance(
    points: NDArray[np.float64],
    bounds: NDArray[np.float64],
    direction: NDArray[np.float64],
    margin_m: float,
) -> float:
    """How far ``points`` (n, 3) must translate along unit ``direction`` (3,) to clear a box.

    ``bounds`` (2, 3) is an axis-aligned box (metres). After the move every
    point lies beyond the box's far side along ``direction`` by ``margin_m``:
    a plane normal to the direction then separates the moved set from the box.
    """
    d = np.asarray(direction, dtype=float)
    corners = np.array(
        [[bounds[i, 0], bounds[j, 1], bounds[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)]
    )
    far = float((corners @ d).max())
    near = float((np.asarray(points) @ d).min())
    return max(far - near, 0.0) + margin_m
