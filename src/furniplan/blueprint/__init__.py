"""Loading and validating blueprint files into an ``Assembly``."""

from __future__ import annotations

from furniplan.blueprint.frame import UP_OPTIONS
from furniplan.blueprint.load import load_assembly
from furniplan.blueprint.read import MESH_EXTENSIONS
from furniplan.blueprint.units import UNIT_OPTIONS

__all__ = ["MESH_EXTENSIONS", "UNIT_OPTIONS", "UP_OPTIONS", "load_assembly"]


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "UP_ROTATIONS": "furniplan.blueprint.frame",
    "UNIT_SCALES_M": "furniplan.blueprint.units",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
