"""``DisassemblyPlan``: the order parts leave the assembly and the path each takes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class RemovalPath:
    """How one part leaves the assembly.

    part: the part's name.
    poses: (k, 4, 4) float, ``T_world_part`` along the path, metres; poses[0] is
        the part's final (assembled) pose, poses[-1] is clear of the assembly.
        Consecutive poses are joined by straight-line interpolation (translation
        linear, rotation by slerp); checkers sample between them.
    kind: "line" (one straight translation), "slide" (slide, then lift) or
        "rrt" (a sampled path, possibly with rotation).
    direction: (3,) float, unit direction of the first straight segment, or of
        the straight line from start to end for "rrt".
    obstacles: the names of the parts still present while this part leaves.
    """

    part: str
    poses: NDArray[np.float64]
    kind: str
    direction: NDArray[np.float64]
    obstacles: tuple[str, ...]

    def reversed_poses(self) -> NDArray[np.float64]:
        """(k, 4, 4) the finishing path: from clear of the assembly to home."""
        return self.poses[::-1].copy()


@dataclass(frozen=True)
class SequenceStats:
    """What the search did. Times in seconds."""

    nodes_expanded: int = 0
    collision_checks: int = 0
    rrt_calls: int = 0
    time_s: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class DisassemblyPlan:
    """A full disassembly, and read backwards, an assembly.

    removal_order: part names, first removed first.
    paths: one RemovalPath per part, same order as ``removal_order``.
    strategy: "paper" or "default".
    contact_rule: "connected" or "paper".
    T_world_assembly: (4, 4) float, the rigid motion applied to the assembly as
        loaded before planning (identity for "as-is"; a stable resting pose for
        "auto"): the plan's world holds ``assembly.transformed(T_world_assembly)``.
    stats: search statistics.
    """

    removal_order: tuple[str, ...]
    paths: tuple[RemovalPath, ...]
    strategy: str
    contact_rule: str
    T_world_assembly: NDArray[np.float64]
    stats: SequenceStats

    @property
    def assembly_order(self) -> tuple[str, ...]:
        """Part names, first placed first: the removal order reversed."""
        return self.removal_order[::-1]

    def path(self, part: str) -> RemovalPath:
        for p in self.paths:
            if p.part == part:
                return p
        raise KeyError(part)

    def final_pose(self, part: str) -> NDArray[np.float64]:
        """(4, 4) ``T_world_part`` of ``part`` assembled, in the plan's world frame."""
        return self.path(part).poses[0]

    def finishing_path(self, part: str) -> NDArray[np.float64]:
        """(k, 4, 4) poses that bring ``part`` home: its removal path reversed."""
        return self.path(part).reversed_poses()
