"""furniplan: plans the two-arm robotic assembly of polygonal furniture from its CAD model."""

from __future__ import annotations

__version__ = "0.1.0"
