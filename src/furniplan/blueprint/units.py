"""Length units of input files, and guessing them from the size of the furniture."""

from __future__ import annotations

import math

from furniplan.errors import BlueprintError

UNIT_SCALES_M = {"mm": 1.0e-3, "cm": 1.0e-2, "m": 1.0}
UNIT_OPTIONS = ("auto", *UNIT_SCALES_M)

# Furniture is roughly 0.1-3 m across; a guess picks the unit that brings the
# largest dimension closest (in ratio) to the middle of that range.
FURNITURE_RANGE_M = (0.1, 3.0)


def check_units(units: str) -> str:
    """``units`` if it is one of ``UNIT_OPTIONS``, else ``BlueprintError`` listing them."""
    if units not in UNIT_OPTIONS:
        raise BlueprintError(
            f"unknown units {units!r}; use one of: {', '.join(UNIT_OPTIONS)} "
            "(--units mm|cm|m|auto)."
        )
    return units


SCALE_RANGE = (0.01, 100.0)
"""``--scale`` factors furniplan accepts: a model at most a hundred times off its size."""


def check_scale(scale: float) -> float:
    """``scale`` if it is a finite factor within ``SCALE_RANGE``, else ``BlueprintError``."""
    low, high = SCALE_RANGE
    if not (math.isfinite(scale) and low <= scale <= high):
        raise BlueprintError(
            f"scale {scale:g}: the model's size factor must be from {low:g} to {high:g} "
            "(--scale 2 plans the furniture twice as large as its files)"
        )
    return scale


def guess_units(largest_dimension: float) -> str:
    """The unit ("mm", "cm" or "m") under which ``largest_dimension`` looks like furniture."""
    low, high = FURNITURE_RANGE_M
    middle = math.sqrt(low * high)
    size = max(largest_dimension, 1e-300)
    return min(UNIT_SCALES_M, key=lambda u: abs(math.log(size * UNIT_SCALES_M[u] / middle)))


def size_warning(units: str, largest_dimension: float) -> str | None:
    """A warning when, read in ``units``, the assembly is not furniture-sized
    (``largest_dimension`` in file units, times any ``--scale``)."""
    low, high = FURNITURE_RANGE_M
    size_m = largest_dimension * UNIT_SCALES_M[units]
    if low <= size_m <= high:
        return None
    return (
        f"units: read in {units!r} the assembly is {size_m:.4g} m across, outside the "
        f"{low:g}-{high:g} m of furniture; check --units"
    )
