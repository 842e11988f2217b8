"""What one statics question is about: the model of an assembly in a pose, and a stage.

``StaticModel`` is made once per resting pose (its patches are the costly part); a
``Stage`` names the parts present, those held, and the loads of one moment of a plan.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.config import PlanConfig
from furniplan.errors import ConfigError
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.statics.patch import Patch
from furniplan.statics.patches import contact_patches

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True, eq=False)
class StaticModel:
    """An assembly in one pose as the statics reads it (``static_model``).

    assembly: the assembly in that pose (world frame, z up, the floor at z = 0).
    mass_kg: part name → mass, kg, acting at the part's volume centroid.
    centroid_m: part name → (3,) float, metres, world frame: that centroid
        (``Part.centroid``).
    patches: every contact patch in that pose, between parts and with the floor.
    derived: what the checks derive from the patches once and reuse in every stage
        (``statics.system.wrench_columns``); a cache, never state.
    """

    assembly: Assembly
    mass_kg: Mapping[str, float]
    centroid_m: Mapping[str, NDArray[np.float64]]
    patches: tuple[Patch, ...]
    derived: dict[object, object] = field(default_factory=dict, repr=False)

    def patches_among(self, present: frozenset[str]) -> tuple[Patch, ...]:
        """The patches between parts of ``present`` and between them and the floor."""
        return tuple(p for p in self.patches if p.b in present and (p.a is None or p.a in present))


@dataclass(frozen=True, eq=False)
class Load:
    """A force on a part: ``force_n`` (3,) float, newtons, world frame, applied at
    ``point_m`` (3,) float, metres, world frame (a point of the part, moving with it)."""

    part: str
    force_n: NDArray[np.float64]
    point_m: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Stage:
    """One moment of a plan: the parts present, those held, and the loads on them.

    present: the parts in place. fixed: those of them a gripper holds (immovable).
    loads: forces besides gravity, each on a present part (a load on a fixed part goes
        into its gripper). They come and go: ``check_stage`` asks for the stage to stay
        put with them and without them.
    """

    present: frozenset[str]
    fixed: frozenset[str] = frozenset()
    loads: tuple[Load, ...] = field(default=())

    @property
    def free(self) -> tuple[str, ...]:
        """The present parts nothing holds, sorted."""
        return tuple(sorted(self.present - self.fixed))

    def checked(self, model: StaticModel) -> Stage:
        """This stage, once every name in it is known to be a part of ``model``'s
        assembly, ``fixed`` within ``present`` and every load on a present part."""
        for name in self.present:
            model.assembly.part(name)  # the error lists the valid names
        for label, names in (("held", self.fixed), ("loaded", {ld.part for ld in self.loads})):
            stray = sorted(set(names) - self.present)
            if stray:
                raise ConfigError(
                    f"{label} parts {', '.join(map(repr, stray))} are not present; present "
                    f"are: {', '.join(sorted(self.present)) or 'none'}"
                )
        return self


def static_model(
    assembly: Assembly,
    config: PlanConfig = PlanConfig(),  # noqa: B008 - frozen, safe as a default
    graph: ContactGraph | None = None,
) -> StaticModel:
    """The statics of ``assembly`` in the pose it is given in: part masses (volume ×
    ``config.density_kg_m3``) and contact patches (``graph``: its contact graph, if made)."""
    masses = {p.name: p.volume_m3 * config.density_kg_m3 for p in assembly.parts}
    centroids = {p.name: p.centroid for p in assembly.parts}
    patches = contact_patches(assembly, graph, config.tolerances)
    return StaticModel(assembly, masses, centroids, patches)
