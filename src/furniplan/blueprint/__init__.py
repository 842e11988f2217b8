"""Loading and validating blueprint files into an ``Assembly``."""

from __future__ import annotations

from furniplan.blueprint.frame import UP_OPTIONS
from furniplan.blueprint.units import UNIT_OPTIONS

__all__ = ["UNIT_OPTIONS", "UP_OPTIONS"]


# The package's names, each imported from its module on first use (PEP 562): reading
# a plan back from the cache (``stored.py``) loads no mesh library.
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "UP_ROTATIONS": "furniplan.blueprint.frame",
    "load_assembly": "furniplan.blueprint.load",
    "MESH_EXTENSIONS": "furniplan.blueprint.mesh_files",
    "stored_assembly": "furniplan.blueprint.stored",
    "store_assembly": "furniplan.blueprint.stored",
    "UNIT_SCALES_M": "furniplan.blueprint.units",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
