"""Loading and validating blueprint files into an ``Assembly``."""

from __future__ import annotations

from furniplan.blueprint.frame import UP_OPTIONS
from furniplan.blueprint.load import load_assembly
from furniplan.blueprint.read import MESH_EXTENSIONS
from furniplan.blueprint.units import UNIT_OPTIONS

__all__ = ["MESH_EXTENSIONS", "UNIT_OPTIONS", "UP_OPTIONS", "load_assembly"]
