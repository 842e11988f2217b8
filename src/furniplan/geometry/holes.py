"""``Hole``: one boundary loop of an open mesh, as the loader found and closed it
(``open_mesh.py``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Hole:
    """One boundary loop of an open mesh, in the mesh's coordinates (metres).

    edges: how many open edges the loop has; centre: (3,) its vertices' mean;
    span_m: its largest extent; closed: "fan" when it was closed by a fan, "hull"
    when the part's hull closes it (a convex surface), "shell" when the part collides
    as a shell, "non-manifold" when no shell could be made and the hull stands in.
    """

    edges: int
    centre: tuple[float, float, float]
    span_m: float
    closed: str

    def describe(self, scale: float = 1e3, unit: str = "mm") -> str:
        c = ", ".join(f"{x * scale:.0f}" for x in self.centre)
        return f"{self.edges} edges around ({c}) {unit}, {self.span_m * scale:.0f} {unit} across"
