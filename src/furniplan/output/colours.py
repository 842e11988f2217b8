"""One colour per part, shared by the page and the figures."""

from __future__ import annotations

from matplotlib import colormaps


def part_colours(names: tuple[str, ...] | list[str]) -> dict[str, tuple[float, float, float]]:
    """Distinct RGB colours (0..1) for ``names``, in order: tab10, then tab20 beyond ten parts."""
    cmap = colormaps["tab10" if len(names) <= 10 else "tab20"]
    n = cmap.N
    return {name: tuple(float(c) for c in cmap(i % n)[:3]) for i, name in enumerate(names)}  # type: ignore[misc]
