"""``Verdict``: the answer of a statics check."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Verdict:
    """Whether a stage stays put, and when not, which part cannot be held and why.

    stays: contact forces exist that hold every free part in equilibrium.
    part: the free part that cannot be held (None when it stays).
    reason: one line for a person, with the numbers ("" when it stays).
    """

    stays: bool
    part: str | None = None
    reason: str = ""
