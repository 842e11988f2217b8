"""The files of a plan: ``write_outputs`` writes every one as a set (``file_set``), all
carrying its id; ``write_html`` writes the replay page alone."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from furniplan import phase_clock
from furniplan.geometry.assembly import Assembly
from furniplan.io.plan_json import plan_id, plan_json
from furniplan.output.file_set import check_writable, write_set
from furniplan.output.files import write_atomic
from furniplan.plan import Plan

OUTPUT_NAMES = ("plan.json", "plan.html", "exploded.png", "storyboard.png")
FIGURES = ("exploded.png", "storyboard.png")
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
def write_outputs(plan: Plan, assembly: Assembly, out_dir: Path) -> Written:
    """Write plan.json, plan.html, exploded.png and storyboard.png into ``out_dir``.

    All or none: the folder holds the previous set until every file is written.
    plan.json and the page are always written (a plan found is never lost); a
    figure whose turn comes after the command's deadline is skipped, and any
    older file of its name removed, so the folder never mixes two plans.
    """
    # Here, not above: checking the folder at the start loads neither matplotlib
    # nor the page's arm models (and through them MuJoCo).
    from furniplan.output.bounded import Bounded
    from furniplan.output.draw3d import png_bytes
    from furniplan.output.figures import exploded_figure, storyboard_figure
    from furniplan.output.html import replay_html

    pid = plan_id(plan, assembly)
    meta = {PNG_ID_KEY: pid}
    makers: tuple[tuple[str, Callable[[], bytes]], ...] = (
        ("plan.json", lambda: plan_json(plan, assembly, Path(out_dir) / "plan.json").encode()),
        ("plan.html", lambda: replay_html(plan, assembly, plan_id=pid).encode()),
        ("exploded.png", lambda: png_bytes(exploded_figure(plan, assembly), metadata=meta)),
        (
            "storyboard.png",
            lambda: png_bytes(storyboard_figure(plan, assembly), dpi=90, metadata=meta),
        ),
    )
    # A render cannot be interrupted: each runs where the deadline can stop it, all
    # begun at once (a core each), while this process writes the rest.
    started = {name: Bounded(make) for name, make in makers if name in FIGURES}
    made: dict[str, bytes | None] = {n: make() for n, make in makers if n not in FIGURES}
    made |= {name: bounded.result() for name, bounded in started.items()}
    files = {name: data for name, data in made.items() if data is not None}
    skipped = [name for name, _ in makers if made[name] is None]
    write_set(Path(out_dir), files, pid, OUTPUT_NAMES)
    out = Path(out_dir)
    return Written(tuple(out / n for n in OUTPUT_NAMES if n in files), tuple(skipped), pid)


def write_html(plan: Plan, assembly: Assembly, path: Path, fps: float | None = None) -> Path:
    """Write the replay page of ``plan`` (``assembly`` is the one planned) to ``path``
    (``fps``: frames a second, default ``replay_data.FPS``)."""
    from furniplan.output.html import replay_html
    from furniplan.output.replay_data import FPS

    fps = FPS if fps is None else fps
    return write_atomic(path, replay_html(plan, assembly, plan_id=plan_id(plan, assembly), fps=fps))
