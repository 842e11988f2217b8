"""Batch-planning benchmark: 1 worker, 2 workers and a local Ray cluster in the same run.

    python bench/batch.py [--quick] [--arms] [--timeout S] [--bookshelves N] [--no-ray]

Cases: the IKEA dev set (when present) and N generated bookshelves of 5, 6,
... parts (default 20; mm). Every mode plans the same inputs into a fresh
output folder. Wall time is that of ``run_batch`` (worker start-up included;
the Ray cluster's start is reported on its own). The speedup of a mode is the
1-worker wall time of this run divided by the mode's. A mode's summary is
"correct" when every assembly got a record and each status equals the
1-worker run's. Writes bench/results/batch.csv and each mode's summary.csv as
bench/results/batch_summary_<mode>.csv.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from furniplan.batch import BatchSettings, LocalRunner, RayRunner, read_csv, run_batch
from furniplan.batch.summary import counts_text
from furniplan.models import bookshelf_options_for_parts, write_model

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
DATA = HERE.parent.parent / "shared" / "data"
QUICK_IKEA = ("chair_agne_0010", "cabinet_akurum_0011", "shelf_lillagen_0927", "tvunit_lack_0829")


def _inputs(root: Path, bookshelves: int, quick: bool) -> list[Path]:
    shelves = root / "bookshelves"
    for n in range(5, 5 + bookshelves):
        options: dict[str, Any] = bookshelf_options_for_parts(n)
        write_model("bookshelf", shelves / f"bookshelf_{n:03d}", **options)
    paths = [shelves]
    ikea = DATA / "ikea-dev"
    if ikea.is_dir():
        paths += [ikea / name for name in QUICK_IKEA] if quick else [ikea]
    return paths


def _mode(name: str, runner, paths: list[Path], out: Path, arms: bool, timeout_s: float) -> dict:
    console = Console(file=open(os.devnull, "w"))  # noqa: SIM115 - one per mode
    t = time.perf_counter()
    settings = BatchSettings(arms=arms, timeout_s=timeout_s)
    report = run_batch(paths, out, runner, settings=settings, console=console)
    wall = time.perf_counter() - t
    statuses = {r["name"]: r["status"] for r in read_csv(out / "summary.csv")}
    RESULTS.mkdir(exist_ok=True)
    slug = name.split(" (")[0].replace(" ", "_")
    shutil.copyfile(out / "summary.csv", RESULTS / f"batch_summary_{slug}.csv")
    return {
        "mode": name,
        "wall_s": wall,
        "assemblies": report.total,
        "statuses": statuses,
        "counts": counts_text(list(report.results)),
        "work_s": sum(r.total_s for r in report.results),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 IKEA models and 6 bookshelves")
    ap.add_argument("--arms", action="store_true", help="also plan the two-arm stage")
    ap.add_argument("--timeout", type=float, default=60.0, help="per assembly (default 60 s)")
    ap.add_argument("--bookshelves", type=int, default=None, help="default 20 (6 with --quick)")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray mode")
    args = ap.parse_args()
    n_shelves = args.bookshelves if args.bookshelves is not None else (6 if args.quick else 20)
    console = Console()
    load_before = os.getloadavg()
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="furniplan-bench-") as tmp:
        root = Path(tmp)
        paths = _inputs(root, n_shelves, args.quick)
        for name, workers in (("1 worker", 1), ("2 workers", 2)):
            console.print(f"running: {name}")
            rows.append(
                _mode(name, LocalRunner(workers), paths, root / f"out{workers}", args.arms,
                      args.timeout)
            )  # fmt: skip
        if not args.no_ray:
            try:
                import ray
            except ImportError:
                console.print("ray is not installed: skipping the Ray mode (pip install ray)")
            else:
                console.print("running: ray (local, 2 CPUs)")
                t = time.perf_counter()
                ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
                start_s = time.perf_counter() - t
                try:
                    row = _mode("ray local (2 CPUs)", RayRunner(None), paths, root / "out_ray",
                                args.arms, args.timeout)  # fmt: skip
                finally:
                    ray.shutdown()
                row["startup_s"] = start_s
                rows.append(row)

    base = rows[0]
    table = Table("mode", "assemblies", "wall (s)", "speedup", "sum of task times (s)",
                  "cluster start (s)", "statuses", "summary correct")  # fmt: skip
    for r in rows:
        r["speedup"] = base["wall_s"] / r["wall_s"]
        r["correct"] = r["statuses"] == base["statuses"] and len(r["statuses"]) == r["assemblies"]
        table.add_row(
            r["mode"],
            str(r["assemblies"]),
            f"{r['wall_s']:.1f}",
            f"{r['speedup']:.2f}x",
            f"{r['work_s']:.1f}",
            f"{r['startup_s']:.1f}" if "startup_s" in r else "",
            r["counts"],
            "yes" if r["correct"] else "NO",
        )
    console.print(table)
    for r in rows[1:]:
        differ = {
            n: (s, r["statuses"].get(n)) for n, s in base["statuses"].items()
            if r["statuses"].get(n) != s
        }  # fmt: skip
        if differ:
            console.print(f"{r['mode']}: statuses differ from 1 worker: {differ}")
    console.print(
        f"CPUs available: {len(os.sched_getaffinity(0))}; arms: {args.arms}; load average "
        f"(1 min) before {load_before[0]:.1f}, after {os.getloadavg()[0]:.1f} "
        "(other processes on the machine skew the speedups)"
    )
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / "batch.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mode", "assemblies", "wall_s", "speedup", "work_s", "startup_s", "statuses",
                    "correct"])  # fmt: skip
        for r in rows:
            w.writerow([r["mode"], r["assemblies"], f"{r['wall_s']:.2f}", f"{r['speedup']:.3f}",
                        f"{r['work_s']:.2f}", f"{r.get('startup_s', 0.0):.2f}", r["counts"],
                        r["correct"]])  # fmt: skip
    console.print(f"wrote {RESULTS / 'batch.csv'}")


if __name__ == "__main__":
    main()
