"""``SequenceMemo``: what the disassembly planner finds that no exclusion changes,
kept across its calls for one plan request.

The two-arm planner asks ``plan_disassembly`` again each time an order fails (and
for each resting pose it turns to), forbidding a few removals more. The assembly
in each pose, its contact graph and collision world, the straight and sliding
moves of every part and what blocks each, which obstacles each move's path is
free of, the SE(3) RRT-Connect answers by (part, obstacles) and the cavity tests
do not depend on what is forbidden: a memo keeps them, by pose, for the next call.

Every kept answer is a function of what it is keyed by (the RRT budgets are
counted in checks, never seconds; a query cut by the deadline raises and is not
kept), and every call starts its own search from the moves as swept, learning
blockers, failures and proofs as a fresh call does. So a call with a memo makes
the choices, and returns the plan, a fresh call makes; it only asks the collision
world and RRT-Connect less. Its stats stay its own: ``collision_checks`` the checks
it made, ``rrt_calls`` the queries its search asked (answered from the memo or
not), the times those of its own work.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.config import PlanConfig, Tolerances
from furniplan.geometry.assembly import Assembly
from furniplan.sequence.blocking import MoveMemo
from furniplan.sequence.enclosure import CavityMemo
from furniplan.sequence.orientation import resting_poses
from furniplan.sequence.removal_rrt import RrtMemo
from furniplan.sequence.world import Contacts, World


@dataclass(eq=False)
class PosedMemo:
    """One resting pose's: the assembly turned into it, its contact graph and collision
    world, and the answers its searches share."""

    assembly: Assembly
    contacts: Contacts
    world: World
    moves: MoveMemo = field(default_factory=MoveMemo)
    rrt: RrtMemo = field(default_factory=dict)
    cavities: CavityMemo = field(default_factory=CavityMemo)


_Key = tuple[bytes, Tolerances, int, float]


@dataclass(eq=False)
class SequenceMemo:
    """What the calls of ``plan_disassembly`` for one assembly share (module doc).

    It serves the one assembly object it first served (another raises ``ValueError``);
    its poses are kept by ``T_world_assembly`` and the options the answers depend on
    (tolerances, seed, RRT budget). ``world``: a collision world of that assembly as
    given, for its as-is pose (None: built when needed).
    """

    world: World | None = None
    _assembly: Assembly | None = field(default=None, init=False)
    _resting: list[NDArray[np.float64]] | None = field(default=None, init=False)
    _poses: dict[_Key, PosedMemo] = field(default_factory=dict, init=False)

    def serve(self, assembly: Assembly) -> None:
        """Take ``assembly`` as the one served; raises ``ValueError`` for another."""
        if self._assembly is None:
            self._assembly = assembly
        elif self._assembly is not assembly:
            raise ValueError("a SequenceMemo serves the calls for one assembly only")

    def resting_poses(self) -> list[NDArray[np.float64]]:
        """The served assembly's resting poses (``orientation.resting_poses``), found once."""
        assert self._assembly is not None, "serve() first"
        if self._resting is None:
            self._resting = resting_poses(self._assembly)
        return [T.copy() for T in self._resting]

    def posed(self, T_world_assembly: NDArray[np.float64], config: PlanConfig) -> PosedMemo | None:
        """What was kept for the pose ``T_world_assembly`` under ``config``, or None."""
        return self._poses.get(_key(T_world_assembly, config))

    def keep(
        self, T_world_assembly: NDArray[np.float64], config: PlanConfig, posed: PosedMemo
    ) -> PosedMemo:
        """Keep ``posed`` for the pose (the one kept first, if any, is returned)."""
        return self._poses.setdefault(_key(T_world_assembly, config), posed)

    @property
    def poses(self) -> int:
        """How many resting poses have something kept."""
        return len(self._poses)


def _key(T: NDArray[np.float64], config: PlanConfig) -> _Key:
    T = np.ascontiguousarray(T, dtype=np.float64)
    return (T.tobytes(), config.tolerances, config.seed, config.rrt_time_s)
