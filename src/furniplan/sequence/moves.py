"""``Move``: one way a part can leave, and the parts that stop it.

A move is free among a set S of remaining parts iff none of its blockers is in
S. Blockers of straight lines and slides are found pairwise (a path is free
among a union of obstacles iff it is free of each one), so they are exact. A
sampled (RRT) path planned among S_free is known free among every subset of
S_free; it is stored with blockers = every other part not in S_free, which is
sound and makes all moves reusable by the same set test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

KINDS = ("line", "slide", "rrt")


@dataclass(frozen=True, eq=False)
class Move:
    """A removal motion of one part.

    part: the moving part's name.
    kind: "line", "slide" or "rrt".
    label: what the motion is, for people ("+z", "slide -x along top, then +z").
    direction: (3,) float, unit direction of the first straight segment (of the
        start-to-end line for "rrt").
    poses: (k, 4, 4) float, ``T_world_part`` along the motion, poses[0] the
        final pose; consecutive poses are joined by translation + slerp.
    blockers: names of the parts that, if present, make the motion collide.
    """

    part: str
    kind: str
    label: str
    direction: NDArray[np.float64]
    poses: NDArray[np.float64]
    blockers: frozenset[str]

    def free_in(self, remaining: frozenset[str]) -> bool:
        """Whether the motion is collision-free while ``remaining`` parts are present."""
        return self.blockers.isdisjoint(remaining)


def straight_poses(
    T_start: NDArray[np.float64], offsets: list[NDArray[np.float64]]
) -> NDArray[np.float64]:
    """(k + 1, 4, 4) poses: ``T_start`` then translated by the running sum of ``offsets`` (3,)."""
    poses = [np.asarray(T_start, dtype=float).copy()]
    for off in offsets:
        T = poses[-1].copy()
        T[:3, 3] += off
        poses.append(T)
    return np.array(poses)
