"""The model registry: ``MODELS`` by name, ``make_model`` and the contacts by construction."""

from __future__ import annotations

from typing import Any

import trimesh

from furniplan.errors import ConfigError
from furniplan.models import bookshelf, box, cabinet, drawer, table
from furniplan.models.panels import ModelParts
from furniplan.models.spec import ModelSpec

MODELS: dict[str, ModelSpec] = {
    spec.name: spec for spec in (box.SPEC, table.SPEC, bookshelf.SPEC, cabinet.SPEC, drawer.SPEC)
}


def model_spec(name: str) -> ModelSpec:
    """The spec of model ``name``; the error lists the valid models."""
    try:
        return MODELS[name]
    except KeyError:
        listing = "\n".join(f"  {n}: {s.summary}" for n, s in MODELS.items())
        raise ConfigError(f"no model named {name!r}; the models are:\n{listing}") from None


def build_model(name: str, **options: Any) -> ModelParts:
    """Parts and the contacts by construction of model ``name`` with ``options``."""
    spec = model_spec(name)
    return spec.build(spec.resolve(options))


def make_model(name: str, **options: Any) -> dict[str, trimesh.Trimesh]:
    """The parts of model ``name``: part name -> closed mesh in mm, at its assembled pose.

    z up, the assembly centred on x = y = 0 and resting on z = 0. Options are
    given by name (numbers, or strings from a command line) and default as in
    ``MODELS[name].options``. Unknown names or bad options raise ``ConfigError``
    listing the valid models or options with their ranges.
    """
    return build_model(name, **options).parts


def model_contacts(name: str, **options: Any) -> frozenset[tuple[str, str]]:
    """The pairs of parts that touch face to face by construction, each pair sorted."""
    return build_model(name, **options).contacts
