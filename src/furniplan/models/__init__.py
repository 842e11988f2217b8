"""Parametric furniture generators: meshes in mm, each part at its assembled pose.

``make_model(name, **options)`` builds a model, ``write_model`` writes it as a
blueprint folder of binary STL files, ``MODELS`` lists the families and their
options.
"""

from __future__ import annotations

from furniplan.models.bookshelf import bookshelf_options_for_parts
from furniplan.models.panels import ModelParts
from furniplan.models.registry import (
    MODELS,
    build_model,
    make_model,
    model_contacts,
    model_spec,
)
from furniplan.models.spec import ModelSpec
from furniplan.models.write import write_model

__all__ = [
    "MODELS",
    "ModelParts",
    "ModelSpec",
    "bookshelf_options_for_parts",
    "build_model",
    "make_model",
    "model_contacts",
    "model_spec",
    "write_model",
]
