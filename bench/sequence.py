"""Disassembly-planning benchmark: the paper's strategy against the default, in the same run.

    python bench/sequence.py [--quick] [--paper-timeout S] [--no-check] [--only CASE ...]
                             [--strategies paper default] [--baseline SRC]

Each (case, strategy) runs in its own subprocess, so peak memory (ru_maxrss)
is that case's alone. Cases: the paper's box and table, bookshelves of about
5, 10, 20, 50 and 100 parts, and the IKEA dev set when present. Every plan is
judged by the independent checker (furniplan.check). Writes
bench/results/sequence.csv and bench/results/sequence_scaling.png and prints a
table with speedups (paper time / default time) and the targets. With
``--baseline SRC`` (the ``src`` folder of another furniplan tree, e.g. an export
of main) each case's default strategy also runs on that code, right after this
tree's, and the table adds the baseline's time over this tree's and whether
both gave the same result (order and kinds of motion, or the same outcome).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
RESULTS = HERE / "results"
DATA = REPO.parent / "shared" / "data"
BOOKSHELF_SIZES = (5, 10, 20, 50, 100)
QUICK_BOOKSHELF_SIZES = (5, 10, 20)
TABLE_SPEEDUP_TARGET = 20.0
BIG_SHELF_TIME_S, BIG_SHELF_MEMORY_MB = 10.0, 1024.0
DEFAULT_TIMEOUT_S = 600.0  # the default strategy is timed to completion, not cut off

FIELDS = (
    "case",
    "parts",
    "strategy",
    "result",
    "checked",
    "plan_s",
    "load_s",
    "check_s",
    "nodes",
    "collision_checks",
    "rrt_calls",
    "peak_rss_mb",
    "detail",
)


def _cases(quick: bool) -> list[str]:
    sizes = QUICK_BOOKSHELF_SIZES if quick else BOOKSHELF_SIZES
    cases = ["box", "table", *(f"bookshelf-{n}" for n in sizes)]
    ikea = DATA / "ikea-dev"
    if not quick and ikea.is_dir():
        cases += [f"ikea:{p.name}" for p in sorted(ikea.iterdir()) if p.is_dir()]
    return cases


def _load(case: str):
    """The case's ``Assembly``; generated models are written to a temporary folder first."""
    from furniplan.blueprint.load import load_assembly
    from furniplan.models import bookshelf_options_for_parts, write_model

    if case.startswith("ikea:"):
        return load_assembly(DATA / "ikea-dev" / case.split(":", 1)[1], units="m")
    name, options = case, {}
    if case.startswith("bookshelf-"):
        name, options = "bookshelf", bookshelf_options_for_parts(int(case.split("-", 1)[1]))
    with tempfile.TemporaryDirectory() as folder:
        write_model(name, Path(folder), overwrite=True, **options)
        return load_assembly(folder, units="mm")


def _worker(case: str, strategy: str, timeout_s: float, check: bool) -> dict:
    """Plan one case in this process and measure it."""
    from furniplan.config import PlanConfig, Tolerances
    from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
    from furniplan.sequence.planner import plan_disassembly

    t0 = time.perf_counter()
    assembly = _load(case)
    row: dict = {"case": case, "parts": len(assembly.parts), "strategy": strategy}
    row["load_s"] = time.perf_counter() - t0
    limit_s = timeout_s if strategy == "paper" else max(timeout_s, DEFAULT_TIMEOUT_S)
    config = PlanConfig(strategy=strategy, timeout_s=limit_s)
    t0 = time.perf_counter()
    plan = None
    try:
        plan = plan_disassembly(assembly, config)
        row["result"] = "plan"
    except NoPlanPossible as error:
        row["result"], row["detail"] = "no plan", error.reason
    except BudgetExhausted as error:  # not proven: a sampling budget cut some removal
        row["result"], row["detail"] = "budget", str(error).splitlines()[0]
    except PlanningTimeout as error:
        row["result"], row["detail"] = "timeout", str(error).splitlines()[0]
    row["plan_s"] = time.perf_counter() - t0
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    if plan is not None:
        row.update(
            nodes=plan.stats.nodes_expanded,
            collision_checks=plan.stats.collision_checks,
            rrt_calls=plan.stats.rrt_calls,
            detail=" ".join(plan.removal_order) if len(plan.removal_order) <= 12 else "",
            motions=" ".join(p.kind for p in plan.paths),
        )
        if check:
            from furniplan.check import check_disassembly

            t0 = time.perf_counter()
            errors = check_disassembly(assembly, plan, Tolerances())
            row["check_s"] = time.perf_counter() - t0
            row["checked"] = "ok" if not errors else f"FAIL ({len(errors)}): {errors[0]}"
    return row


def _run(case: str, strategy: str, timeout_s: float, check: bool, src: str | None = None) -> dict:
    """Run ``_worker`` in a fresh interpreter (on the furniplan under ``src`` when given);
    a hard limit backs the planner's own timeout."""
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", case, strategy]
    command += ["--paper-timeout", str(timeout_s)] + ([] if check else ["--no-check"])
    env = dict(os.environ, MPLBACKEND="Agg")
    if src is not None:
        env["PYTHONPATH"] = str(Path(src).resolve())
    try:
        done = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=2 * max(timeout_s, DEFAULT_TIMEOUT_S) + 300,
            env=env,
        )
    except subprocess.TimeoutExpired:
        return {"case": case, "strategy": strategy, "result": "killed", "detail": "hard limit"}
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if done.returncode != 0 or not lines:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return {"case": case, "strategy": strategy, "result": "error", "detail": tail}
    return json.loads(lines[-1])


def _fmt(value, digits: int = 3) -> str:
    if value is None or value == "":
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _speedups(rows: list[dict]) -> dict[str, str]:
    """case -> 'paper time / default time' (a lower bound when the paper strategy timed out)."""
    by = {(r["case"], r["strategy"]): r for r in rows}
    out = {}
    for case in dict.fromkeys(r["case"] for r in rows):
        paper, default = by.get((case, "paper")), by.get((case, "default"))
        if not paper or not default or not default.get("plan_s"):
            continue
        ratio = paper.get("plan_s", 0.0) / max(default["plan_s"], 1e-9)
        out[case] = (">" if paper.get("result") == "timeout" else "") + f"{ratio:.1f}x"
    return out


def _outcome(row: dict) -> tuple:
    """What a run decided, to compare two trees: the order and motions, or the outcome."""
    if row.get("result") == "plan":
        return ("plan", row.get("detail"), row.get("motions"))
    return (row.get("result"), (row.get("detail") or "")[:200])


def _vs_baseline(rows: list[dict], baseline: list[dict]) -> dict[str, str]:
    """case -> 'baseline time / this time' of the default strategy (a lower bound, ``>``,
    when the baseline timed out), and whether both trees decided the same."""
    mine = {r["case"]: r for r in rows if r["strategy"] == "default"}
    out = {}
    for b in baseline:
        r = mine.get(b["case"])
        if r is None or not r.get("plan_s") or not b.get("plan_s"):
            continue
        same = "same" if _outcome(r) == _outcome(b) else "DIFFERENT"
        bound = ">" if b.get("result") == "timeout" else ""  # the baseline was cut off
        out[b["case"]] = f"{bound}{b['plan_s'] / max(r['plan_s'], 1e-9):.2f}x {same}"
    return out


def _table(rows: list[dict], speedups: dict[str, str], vs: dict[str, str] | None = None) -> str:
    head = (
        "case",
        "parts",
        "strategy",
        "result",
        "checked",
        "plan s",
        "nodes",
        "coll.checks",
        "rrt",
        "peak MB",
        "speedup",
        "vs baseline",
    )
    vs = vs or {}
    lines = [head]
    for r in rows:
        checked = r.get("checked", "-")
        lines.append(
            (
                r["case"],
                _fmt(r.get("parts")),
                r["strategy"],
                r.get("result", "-"),
                checked if len(checked) < 30 else checked[:27] + "...",
                _fmt(r.get("plan_s")),
                _fmt(r.get("nodes")),
                _fmt(r.get("collision_checks")),
                _fmt(r.get("rrt_calls")),
                _fmt(r.get("peak_rss_mb"), 4),
                speedups.get(r["case"], "") if r["strategy"] == "default" else "",
                vs.get(r["case"], "") if r["strategy"] == "default" else "",
            )
        )
    widths = [max(len(str(line[i])) for line in lines) for i in range(len(head))]
    text = ["  ".join(str(c).ljust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(text)


def _targets(rows: list[dict]) -> list[str]:
    by = {(r["case"], r["strategy"]): r for r in rows}
    out = []
    paper, default = by.get(("table", "paper")), by.get(("table", "default"))
    if paper and default and default.get("plan_s"):
        ratio = paper.get("plan_s", 0.0) / max(default["plan_s"], 1e-9)
        bound = " (lower bound: paper timed out)" if paper.get("result") == "timeout" else ""
        verdict = "met" if ratio >= TABLE_SPEEDUP_TARGET else "NOT met"
        out.append(
            f"table: default {ratio:.1f}x faster than paper{bound}; "
            f"target >= {TABLE_SPEEDUP_TARGET:.0f}x: {verdict}"
        )
    big = by.get(("bookshelf-100", "default"))
    if big:
        ok = (
            big.get("result") == "plan"
            and big.get("plan_s", 1e9) < BIG_SHELF_TIME_S
            and big.get("peak_rss_mb", 1e9) < BIG_SHELF_MEMORY_MB
        )
        out.append(
            f"bookshelf-100 default: {big.get('result')}, {_fmt(big.get('plan_s'))} s, "
            f"{_fmt(big.get('peak_rss_mb'), 4)} MB peak; target < {BIG_SHELF_TIME_S:.0f} s "
            f"and < {BIG_SHELF_MEMORY_MB:.0f} MB: {'met' if ok else 'NOT met'}"
        )
    return out


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for strategy, marker in (("paper", "o"), ("default", "s")):
        pts = [
            (r["parts"], r["plan_s"], r.get("result"))
            for r in rows
            if r["strategy"] == strategy and r["case"].startswith("bookshelf-") and r.get("plan_s")
        ]
        if not pts:
            continue
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=marker, label=strategy)
        for n, t, result in pts:
            if result != "plan":
                ax.annotate(result, (n, t), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("parts (bookshelf)")
    ax.set_ylabel("planning time, s")
    ax.set_title("Disassembly planning time: paper vs default strategy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small cases only, short timeout")
    parser.add_argument("--paper-timeout", type=float, default=None, help="seconds per case")
    parser.add_argument("--no-check", action="store_true", help="skip the independent checker")
    parser.add_argument("--only", nargs="*", metavar="CASE", help="run just these cases")
    parser.add_argument(
        "--strategies", nargs="*", default=["paper", "default"], choices=["paper", "default"]
    )
    parser.add_argument("--baseline", metavar="SRC", help="also run the default on this src")
    parser.add_argument("--worker", nargs=2, metavar=("CASE", "STRATEGY"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    timeout_s = args.paper_timeout or (30.0 if args.quick else 120.0)
    if args.worker:
        print(json.dumps(_worker(*args.worker, timeout_s, not args.no_check)))
        return 0

    rows, baseline = [], []
    for case in args.only or _cases(args.quick):
        for strategy in args.strategies:
            runs = [(rows, None, "")]
            if strategy == "default" and args.baseline:
                runs.append((baseline, args.baseline, " (baseline)"))
            for into, src, tag in runs:
                row = _run(case, strategy, timeout_s, not args.no_check, src)
                into.append(row)
                print(
                    f"{case:>28} {strategy:>8}{tag}: {row.get('result')} "
                    f"{_fmt(row.get('plan_s'))} s {row.get('checked', '')}",
                    flush=True,
                )
    speedups = _speedups(rows)
    print()
    vs = _vs_baseline(rows, baseline)
    print(_table(rows, speedups, vs))
    print()
    for line in _targets(rows):
        print(line)
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "_quick" if args.quick else "_only" if args.only else ""
    with open(RESULTS / f"sequence{suffix}.csv", "w", newline="") as f:
        fields = [*FIELDS, "speedup", "vs_baseline"]
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            extra = {"speedup": speedups.get(r["case"], "")}
            if r["strategy"] == "default":
                extra["vs_baseline"] = vs.get(r["case"], "")
            writer.writerow({**r, **extra})
    _plot(rows, RESULTS / f"sequence_scaling{suffix}.png")
    print(f"\nwrote {RESULTS / f'sequence{suffix}.csv'} and sequence_scaling{suffix}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
