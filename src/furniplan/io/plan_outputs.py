"""The files of a plan: ``write_outputs`` writes every one as a set (``file_set``), all
carrying its id; ``write_html`` writes the replay page alone."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from furniplan import phase_clock
from furniplan.geometry.assembly import Assembly
from furniplan.io.plan_json import plan_id, plan_json_text, plan_to_dict
from furniplan.output.figure_worker import FIGURE_NAMES, PAGE_NAME, FigureWorker, figure_makers
from furniplan.output.file_set import check_writable, write_set
from furniplan.output.files import write_atomic
from furniplan.plan import Plan

if TYPE_CHECKING:
    from furniplan.output.bounded import Bounded

OUTPUT_NAMES = ("plan.json", "plan.html", "exploded.png", "storyboard.png")
FIGURES = FIGURE_NAMES
PNG_ID_KEY = "furniplan-plan-id"


@dataclass(frozen=True)
class Written:
    """paths: the files written, in ``OUTPUT_NAMES`` order; skipped: figures left out
    because the command's deadline had passed; plan_id: the id they all carry."""

    paths: tuple[Path, ...]
    skipped: tuple[str, ...]
    plan_id: str


def check_out_dir(out_dir: Path) -> None:
    """Refuse (``ConfigError``) a folder holding output names furniplan did not write."""
    check_writable(Path(out_dir), OUTPUT_NAMES)


@phase_clock.timed("outputs")
def write_outputs(
    plan: Plan, assembly: Assembly, out_dir: Path, figures: FigureWorker | None = None
) -> Written:
    """Write plan.json, plan.html, exploded.png and storyboard.png into ``out_dir``.

    All or none: the folder holds the previous set until every file is written.
    plan.json and the page are always written (a plan found is never lost); a
    figure whose turn comes after the command's deadline is skipped, and any
    older file of its name removed, so the folder never mixes two plans.
    figures: a worker begun with ``assembly`` that draws the figures (the same
        bytes), its modules loaded while the plan was made.
    """
    # Once: the id is that of this very record (where the files are is no part of it).
    record = plan_to_dict(plan, assembly, Path(out_dir) / "plan.json")
    pid = str(record["plan_id"])
    meta = {PNG_ID_KEY: pid}

    def page() -> bytes:
        # Here, not above: checking the folder at the start loads neither matplotlib
        # nor the page's arm models (and through them MuJoCo).
        from furniplan.output.html import replay_html

        return replay_html(plan, assembly, plan_id=pid).encode()

    # A render cannot be interrupted: each runs where the deadline can stop it, all
    # begun at once (a core each), while this process writes the rest. The worker also
    # makes the page, its modules loaded while the plan was made.
    sent = figures is not None and figures.send(plan, meta, page_id=pid)
    started = {} if sent else _begin_figures(plan, assembly, meta)
    text = plan_json_text(record).encode()
    pages = {} if sent else {PAGE_NAME: page()}
    drawn = figures.result() if figures is not None and sent else None
    if drawn is None:  # no worker, or it died: drawn here
        started = started or _begin_figures(plan, assembly, meta)
        drawn = {name: bounded.result() for name, bounded in started.items()}
    made: dict[str, bytes | None] = {"plan.json": text}
    made[PAGE_NAME] = drawn.pop(PAGE_NAME, None) or pages.get(PAGE_NAME) or page()
    made |= drawn
    files = {name: data for name, data in made.items() if data is not None}
    skipped = [name for name in OUTPUT_NAMES if name in made and made[name] is None]
    write_set(Path(out_dir), files, pid, OUTPUT_NAMES)
    out = Path(out_dir)
    return Written(tuple(out / n for n in OUTPUT_NAMES if n in files), tuple(skipped), pid)


def _begin_figures(plan: Plan, assembly: Assembly, meta: dict[str, str]) -> dict[str, Bounded]:
    """Each figure begun where the deadline can stop it (``Bounded``), by file name."""
    from furniplan.output.bounded import Bounded

    return {name: Bounded(make) for name, make in figure_makers(plan, assembly, meta)}


def write_html(plan: Plan, assembly: Assembly, path: Path, fps: float | None = None) -> Path:
    """Write the replay page of ``plan`` (``assembly`` is the one planned) to ``path``
    (``fps``: frames a second, default ``replay_data.FPS``)."""
    from furniplan.output.html import replay_html
    from furniplan.output.replay_data import FPS

    fps = FPS if fps is None else fps
    return write_atomic(path, replay_html(plan, assembly, plan_id=plan_id(plan, assembly), fps=fps))
