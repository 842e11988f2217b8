"""``Assembly``: the parts of one piece of furniture in the world frame."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import ConfigError
from furniplan.geometry.part import Part


@dataclass(frozen=True, eq=False)
class Assembly:
    """Parts at their final poses, in the paper's world frame.

    The world frame: metres, z up, the assembly centred on x = y = 0 and
    resting on the floor z = 0.

    name: the assembly's name (folder or file stem).
    source: the path it was loaded from.
    parts: the parts, in a stable order (sorted by name).
    T_world_cad: (4, 4) float, maps CAD-file coordinates (in the file's own
        units) into the world frame; includes the unit scale and up-axis change.
    units: the unit the CAD file was read in ("mm", "cm" or "m").
    warnings: problems found while loading that do not stop planning.
    scale: the factor the model was enlarged by (``--scale``; in ``T_world_cad``).
    """

    name: str
    source: str
    parts: tuple[Part, ...]
    T_world_cad: NDArray[np.float64]
    units: str
    warnings: tuple[str, ...] = ()
    scale: float = 1.0

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parts)

    def part(self, name: str) -> Part:
        """The part called ``name``; the error lists the valid names."""
        for p in self.parts:
            if p.name == name:
                return p
        raise ConfigError(f"no part named {name!r}; parts are: {', '.join(self.names)}")

    def transformed(self, T: NDArray[np.float64]) -> Assembly:
        """The assembly moved rigidly by ``T`` (4, 4, world frame): every ``T_world_part``
        (and ``T_world_cad``) left-multiplied by ``T``; meshes and part-frame data stay.

        The identity returns this assembly itself.
        """
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4):
            raise ConfigError(f"an assembly moves by a (4, 4) pose, not {T.shape}")
        if np.array_equal(T, np.eye(4)):
            return self
        return replace(
            self,
            parts=tuple(p.moved(T) for p in self.parts),
            T_world_cad=T @ self.T_world_cad,
        )

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) float, world axis-aligned bounds of all parts, metres."""
        b = np.array([p.bounds for p in self.parts])
        return np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    @property
    def largest_dimension_m(self) -> float:
        """The largest side of the assembly's bounding box (paper, Alg. 1)."""
        return float(np.ptp(self.bounds, axis=0).max())

    def volume_centroid(self, names: tuple[str, ...] | None = None) -> NDArray[np.float64]:
        """(3,) float, the volume-weighted centroid of the named parts (paper, Eq. 4)."""
        parts = self.parts if names is None else tuple(self.part(n) for n in names)
        volumes = np.array([p.volume_m3 for p in parts])
        centroids = np.array([p.centroid for p in parts])
        return (volumes[:, None] * centroids).sum(axis=0) / volumes.sum()
