"""The batch summary: a rich table for the terminal and ``summary.csv``."""

from __future__ import annotations

import csv
import io
from collections import Counter
from pathlib import Path

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.batch.task import STATUSES, Result
from furniplan.output.files import write_atomic
from furniplan.phase_clock import OTHER, PHASES

CSV_NAME = "summary.csv"
CSV_FIELDS = (
    "name",
    "path",
    "status",
    "reason",
    "parts",
    "sequence_s",
    "arm_s",
    "total_s",
    "nodes",
    "peak_rss_mb",
)
# Wall seconds per phase of each task, one column each ("time_load_s", ...).
PHASE_FIELDS = tuple(f"time_{name}_s" for name in (*PHASES, OTHER))
_STYLE = {
    "planned": "green",
    "no-plan": "yellow",
    "budget": "yellow",
    "bad-input": "red",
    "timeout": "magenta",
}


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def write_csv(out_dir: Path, results: list[Result]) -> Path:
    """Write ``summary.csv`` (one row per result, in the order given) atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS + PHASE_FIELDS)
    for r in results:
        phases = r.phase_s or {}
        w.writerow([_cell(getattr(r, f)) for f in CSV_FIELDS]
                   + [_cell(phases.get(f[5:-2])) for f in PHASE_FIELDS])  # fmt: skip
    return write_atomic(out_dir / CSV_NAME, buf.getvalue())


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def counts(results: list[Result]) -> Counter[str]:
    return Counter(r.status for r in results)


def counts_text(results: list[Result]) -> str:
    c = counts(results)
    return ", ".join(f"{c[s]} {s}" for s in STATUSES if c[s])


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else ""


def print_summary(console: Console, results: list[Result], csv_path: Path | None = None) -> None:
    """The key columns, readable at 80 columns: each name whole, the reason wrapped
    (the time per phase, nodes and memory are in ``summary.csv``, every column)."""
    longest = max((len(r.name) for r in results), default=8)
    table = Table(box=box.SIMPLE_HEAD, pad_edge=False, expand=False)
    table.add_column("assembly", no_wrap=True, overflow="fold", min_width=min(longest, 32))
    table.add_column("status", no_wrap=True)
    table.add_column("parts", justify="right", no_wrap=True)
    table.add_column("total s", justify="right", no_wrap=True)
    table.add_column("reason", overflow="fold", ratio=1)
    for r in results:
        style = _STYLE.get(r.status, "bold red")
        table.add_row(
            escape(r.name),
            f"[{style}]{r.status}[/]",
            _cell(r.parts),
            f"{r.total_s:.1f}",
            escape(_first_line(r.reason)),
        )
    console.print(table)
    console.print(f"{len(results)} assemblies: {counts_text(results) or 'none finished'}")
    if csv_path is not None:
        console.print(
            f"every column (sequence and arm seconds, time per phase, nodes, peak memory): "
            f"{escape(str(csv_path))}"
        )
