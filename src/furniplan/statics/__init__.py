"""Statics of a partial assembly: does it stay put, held by some parts or by none?

``static_model`` reads an assembly in one pose (part masses, contact patches) once;
``check_stage`` answers for one stage (the parts present, those held, the loads on them):
a linear program for whether contact forces can hold the parts, and a quadratic one for
whether the friction they need comes from the loads; ``insertion_push`` gives the loads of
one insertion. ``furniplan.sim.push_check`` asks MuJoCo the same question.
"""

from __future__ import annotations

from furniplan.statics.check import check_stage
from furniplan.statics.patch import Patch, PatchKind
from furniplan.statics.patches import contact_patches
from furniplan.statics.push import insertion_push
from furniplan.statics.stage import Load, Stage, StaticModel, static_model
from furniplan.statics.system import PYRAMID_EDGES
from furniplan.statics.verdict import Verdict

__all__ = [
    "PYRAMID_EDGES",
    "Load",
    "Patch",
    "PatchKind",
    "Stage",
    "StaticModel",
    "Verdict",
    "check_stage",
    "contact_patches",
    "insertion_push",
    "static_model",
]


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "least_squares_forces": "furniplan.statics.qp",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
