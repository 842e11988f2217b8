"""``Touching``: what a contact graph offers to code that asks which parts touch."""

from __future__ import annotations

from typing import Protocol


class Touching(Protocol):
    """What the rules need of a contact graph."""

    def neighbours(self, name: str) -> frozenset[str]: ...
