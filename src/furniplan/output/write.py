"""``write_outputs``: every file of a plan, all or none."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from furniplan.geometry.assembly import Assembly
from furniplan.output.figures import write_exploded_png, write_storyboard_png
from furniplan.output.html import write_html
from furniplan.plan import Plan
from furniplan.plan_io import write_plan

OUTPUT_NAMES = ("plan.json", "plan.html", "exploded.png", "storyboard.png")


def _writers(plan: Plan, assembly: Assembly) -> tuple[tuple[str, Callable[[Path], Path]], ...]:
    return (
        ("plan.json", lambda p: write_plan(plan, p, assembly)),
        ("plan.html", lambda p: write_html(plan, assembly, p)),
        ("exploded.png", lambda p: write_exploded_png(plan, assembly, p)),
        ("storyboard.png", lambda p: write_storyboard_png(plan, assembly, p)),
    )


def write_outputs(plan: Plan, assembly: Assembly, out_dir: Path) -> list[Path]:
    """Write plan.json, plan.html, exploded.png and storyboard.png into ``out_dir``.

    Each file is written to a temporary name and renamed into place. If any
    writer fails, the files this call already wrote are removed (older files
    of the same names are then gone too: a folder never mixes two plans) and
    the error propagates.
    """
    out_dir = Path(out_dir)
    written: list[Path] = []
    try:
        for name, write in _writers(plan, assembly):
            written.append(write(out_dir / name))
    except BaseException:
        for p in written:
            p.unlink(missing_ok=True)
        raise
    return written
