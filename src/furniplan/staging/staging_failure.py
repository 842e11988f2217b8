"""Staging that failed, as a typed value: the part, the arm and why (``staging``).
Its own module, beside the staging it reports on, so that staging needs nothing of
the two-arm planning that uses it."""

from __future__ import annotations

from furniplan.errors import NoPlanPossible


class StagingFailed(NoPlanPossible):
    """Part ``part`` cannot wait on the floor for arm ``arm``; ``reason`` says why."""

    part: str

    def __init__(self, part: str, arm: str, reason: str) -> None:
        self.arm = arm
        super().__init__(reason, part=part)

    def __reduce__(self) -> tuple[type[StagingFailed], tuple[str, str, str]]:
        return type(self), (self.part, self.arm, self.reason)
