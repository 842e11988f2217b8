"""One colour per part, shared by the page and the figures."""

from __future__ import annotations

# matplotlib's qualitative maps tab10 and tab20, as bytes: the page needs their colours
# without loading matplotlib (the tests hold them equal to matplotlib's).
TAB10 = "1f77b4 ff7f0e 2ca02c d62728 9467bd 8c564b e377c2 7f7f7f bcbd22 17becf"
TAB20 = (
    "1f77b4 aec7e8 ff7f0e ffbb78 2ca02c 98df8a d62728 ff9896 9467bd c5b0d5 "
    "8c564b c49c94 e377c2 f7b6d2 7f7f7f c7c7c7 bcbd22 dbdb8d 17becf 9edae5"
)


def _rgb(table: str) -> list[tuple[float, float, float]]:
    return [(int(c[0:2], 16) / 255, int(c[2:4], 16) / 255, int(c[4:6], 16) / 255)
            for c in table.split()]  # fmt: skip


def part_colours(names: tuple[str, ...] | list[str]) -> dict[str, tuple[float, float, float]]:
    """Distinct RGB colours (0..1) for ``names``, in order: tab10, then tab20 beyond ten parts."""
    cmap = _rgb(TAB10 if len(names) <= 10 else TAB20)
    return {name: cmap[i % len(cmap)] for i, name in enumerate(names)}
