"""The batch summary: a rich table for the terminal and ``summary.csv``."""

from __future__ import annotations

import csv
import io
from collections import Counter
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.batch.task import STATUSES, Result
from furniplan.output.files import write_atomic
from furniplan.phase_clock import OTHER, PHASES, PhaseSplit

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


def _first_line(text: str, width: int = 70) -> str:
    line = text.strip().splitlines()[0] if text.strip() else ""
    return line if len(line) <= width else line[: width - 1] + "…"


def print_summary(console: Console, results: list[Result]) -> None:
    table = Table("assembly", "status", "parts", "sequence (s)", "arms (s)", "total (s)",
                  "where the time went", "nodes", "peak MiB", "reason")  # fmt: skip
    for r in results:
        style = _STYLE.get(r.status, "bold red")
        table.add_row(
            escape(r.name),
            f"[{style}]{r.status}[/]",
            _cell(r.parts),
            "" if r.sequence_s is None else f"{r.sequence_s:.2f}",
            "" if r.arm_s is None else f"{r.arm_s:.2f}",
            f"{r.total_s:.2f}",
            "" if r.phase_s is None else PhaseSplit(r.phase_s, r.total_s).text(),
            _cell(r.nodes),
            "" if r.peak_rss_mb is None else f"{r.peak_rss_mb:.0f}",
            escape(_first_line(r.reason)),
        )
    console.print(table)
    console.print(f"{len(results)} assemblies: {counts_text(results) or 'none finished'}")
