"""``run_batch``: plan many assemblies with a runner, keeping the output folder resumable."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from furniplan.batch.discover import find_assemblies, make_jobs
from furniplan.batch.store import is_done, save
from furniplan.batch.summary import counts_text, print_summary, write_csv
from furniplan.batch.task import Result, Task, TaskOutput, fault_for


class Runner(Protocol):
    def run(
        self, tasks: list[Task], out_dir: Path, on_output: Callable[[TaskOutput], None]
    ) -> None: ...


@dataclass(frozen=True)
class BatchReport:
    """results: every finished assembly's record, in input order (skipped ones included).
    planned_now: names planned in this run. interrupted: Ctrl-C stopped the run.
    """

    results: tuple[Result, ...]
    planned_now: tuple[str, ...]
    skipped: tuple[str, ...]
    interrupted: bool
    total: int


@dataclass(frozen=True)
class BatchSettings:
    """How every assembly of a batch is planned.

    units: the blueprints' units ("auto": per folder); up: the axis that is up in
    them; arms: plan the two-arm stage too (not only the sequence); timeout_s: the
    planner's time limit per assembly; seed: the planners' random seed; options: the
    plan options (``plan_options.OPTION_NAMES``; default: the plan command's defaults).
    """

    units: str = "auto"
    up: str = "z"
    arms: bool = True
    timeout_s: float = 300.0
    seed: int = 0
    options: Mapping[str, Any] | None = None


def run_batch(
    paths: Sequence[Path],
    out_dir: Path,
    runner: Runner,
    *,
    settings: BatchSettings = BatchSettings(),
    retry_failed: bool = False,
    console: Console | None = None,
) -> BatchReport:
    """Plan every assembly under ``paths`` into ``out_dir``; finished ones are skipped.

    Writes ``<out_dir>/<name>/{plan.json,result.json}`` as each assembly
    finishes and ``<out_dir>/summary.csv`` at the end, also after Ctrl-C
    (then ``interrupted`` is set and unfinished assemblies have no record).
    retry_failed: plan again the assemblies that timed out or crashed. Raises
    ``BlueprintError`` when a path holds no assembly and ``ConfigError`` for a
    bad option.
    """
    console = console or Console()
    out_dir = Path(out_dir)
    s = settings
    jobs = make_jobs(find_assemblies(list(paths)), s.units)
    opts = _options(s.options)
    tasks = [
        Task(j.name, j.path, j.units, s.up, s.arms, s.timeout_s, s.seed, fault_for(j.name), opts)
        for j in jobs
    ]
    out_dir.mkdir(parents=True, exist_ok=True)
    results: dict[str, Result] = {}
    for t in tasks:
        if (r := is_done(out_dir, t, retry_failed)) is not None:
            results[t.name] = r
    skipped = tuple(results)
    todo = [t for t in tasks if t.name not in results]
    if skipped:
        console.print(f"{len(skipped)} of {len(tasks)} already done in {out_dir}; skipping them")

    planned_now: list[str] = []
    interrupted = False
    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[counts]}"),
        console=console,
    )
    with progress:
        bar = progress.add_task("planning", total=len(tasks), completed=len(skipped), counts="")

        def on_output(out: TaskOutput) -> None:
            r = out.result
            save(out_dir, out)
            results[r.name] = r
            planned_now.append(r.name)
            progress.console.print(
                f"{escape(r.name)}: {r.status} ({r.total_s:.1f} s)", highlight=False
            )
            progress.update(bar, advance=1, counts=counts_text(list(results.values())))

        try:
            if todo:
                runner.run(todo, out_dir, on_output)
        except KeyboardInterrupt:
            interrupted = True
    ordered = [results[t.name] for t in tasks if t.name in results]
    print_summary(console, ordered, write_csv(out_dir, ordered))
    if interrupted:
        console.print(
            f"interrupted: {len(tasks) - len(ordered)} not finished; "
            "finished results are kept, run the same command again to continue"
        )
    return BatchReport(tuple(ordered), tuple(planned_now), skipped, interrupted, len(tasks))


def _options(options: Mapping[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    """The plan options with the plan command's defaults filled in, checked."""
    from furniplan.plan_options import OPTION_DEFAULTS, plan_config

    full = dict(OPTION_DEFAULTS)
    full.update(options or {})
    plan_config(full)  # a bad option fails here, before any task starts
    return tuple(sorted(full.items()))
