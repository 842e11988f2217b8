"""What the sequence planner needs of the collision world and the contact graph.

``furniplan.geometry.collision.CollisionWorld`` and
``furniplan.geometry.contacts.ContactGraph`` provide these; the protocols keep
the planner's modules typed against the methods they call.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray


class World(Protocol):
    checks: int

    def penetrates(
        self, part: str, T_world_part: NDArray[np.float64], obstacles: Iterable[str]
    ) -> bool: ...

    def colliding_with(
        self, part: str, T_world_part: NDArray[np.float64], obstacles: Iterable[str]
    ) -> tuple[str, ...]: ...

    def below_floor(self, part: str, T_world_part: NDArray[np.float64]) -> bool: ...

    def path_free(
        self,
        part: str,
        poses: NDArray[np.float64],
        obstacles: Iterable[str],
        floor: bool = True,
    ) -> int | None: ...

    def blockers_along(
        self,
        part: str,
        direction: NDArray[np.float64],
        distance_m: float,
        obstacles: Iterable[str],
    ) -> frozenset[str]: ...


class ContactLike(Protocol):
    normal: NDArray[np.float64]


class Contacts(Protocol):
    def neighbours(self, name: str) -> frozenset[str]: ...

    def contact(self, a: str, b: str) -> ContactLike | None: ...
