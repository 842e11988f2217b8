"""Real size: the IKEA dev set at 2× and 3× in the UR10e cell, and the shipped
examples at 2×, with hollow-core board's density; prints one table.

    python bench/scaled.py [--only NAME ...] [--scales 2 3] [--jobs N] [--timeout S]

Each cell is the real command line in a subprocess, as a user would run it:

    furniplan plan MODEL --units U --scale S --density 350 [--cell CELL] --json --out DIR
    furniplan validate DIR/plan.json --json     (and the independent checker, for a plan)

The dev models plan in ``examples/cells/ur10e-table.yaml`` (two UR10e on a table);
the examples in the default cell (the paper's two UR5s). A cell's answer is
``planned`` (validated and checked), or the exit: 2 proven impossible (reach,
payload: the reason is printed), 3 out of time or samples. Raw records go to
bench/results/scaled.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from real import DATA, EXIT_KIND, GRACE_S, REPO, _held, _reason, _run, check_worker, checked

RESULTS = Path(__file__).resolve().parent / "results" / "scaled.json"
UR10E_CELL = REPO / "examples" / "cells" / "ur10e-table.yaml"
DENSITY = "350"


def cases(scales: list[float]) -> list[dict[str, Any]]:
    """The dev models at each scale in the UR10e cell; the examples at 2× in the default."""
    out = []
    ikea = DATA / "ikea-dev"
    models = sorted(p for p in ikea.iterdir() if p.is_dir()) if ikea.is_dir() else []
    for s in scales:
        out += [{"name": p.name, "path": str(p), "units": "m", "scale": s, "cell": str(UR10E_CELL)}
                for p in models]  # fmt: skip
    for name in ("box", "table", "bookshelf"):
        path = REPO / "examples" / name
        out.append({"name": name, "path": str(path), "units": "mm", "scale": 2.0, "cell": None})
    return out


def run_one(case: dict[str, Any], timeout_s: float) -> dict[str, Any]:
    py = [sys.executable, "-m", "furniplan.cli"]
    rec: dict[str, Any] = {k: case[k] for k in ("name", "scale", "cell")}
    with tempfile.TemporaryDirectory(prefix="furniplan-scaled-") as tmp:
        out = Path(tmp) / "plan"
        cmd = [*py, "plan", case["path"], "--units", case["units"], "--scale", f"{case['scale']:g}"]
        cmd += ["--density", DENSITY, "--json", "--out", str(out), "--timeout", f"{timeout_s:g}"]
        cmd += [] if case["cell"] is None else ["--cell", case["cell"]]
        plan = rec["plan"] = _run(cmd, timeout_s + GRACE_S)
        if plan["exit"] != 0:
            rec["outcome"] = "budget" if plan["killed"] else EXIT_KIND.get(plan["exit"], "error")
            rec["reason"] = _reason(plan["stderr"])
        else:
            rec["outcome"] = "planned"
            plan_json = str(out / "plan.json")
            rec["validate"] = _run([*py, "validate", plan_json, "--json"], 600)
            chk = _run([sys.executable, str(Path(__file__).with_name("real.py")), "--check",
                        plan_json], 600)  # fmt: skip
            rec["check"] = chk["summary"] or {"ok": False, "errors": ["the checker failed"]}
    print(f"{case['name']} ×{case['scale']:g}: {rec['outcome']}", file=sys.stderr, flush=True)
    return rec


def answer(rec: dict[str, Any]) -> str:
    if rec["outcome"] != "planned":
        return f"{rec['outcome']}: {rec.get('reason', '')[:90]}"
    verdict = "validated and checked" if checked(rec) else "validate or checker FAILED"
    return f"planned, {_held(rec)}, {verdict}"


def main() -> None:
    if sys.argv[1:2] == ["--check"]:
        check_worker(sys.argv[2])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, help="model names to run")
    ap.add_argument("--scales", nargs="*", type=float, default=[2.0, 3.0])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=120.0, help="plan seconds per cell")
    args = ap.parse_args()
    todo = [c for c in cases(args.scales) if args.only is None or c["name"] in args.only]
    with ThreadPoolExecutor(args.jobs) as pool:
        records = list(pool.map(lambda c: run_one(c, args.timeout), todo))
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(records, indent=1))
    print(f"{'model':24} {'scale':>5} {'plan s':>7}  answer")
    for rec in records:
        wall = rec["plan"]["wall_s"]
        print(f"{rec['name']:24} {rec['scale']:5g} {wall:7.1f}  {answer(rec)}")
    for s in sorted({r["scale"] for r in records}):
        group = [r for r in records if r["scale"] == s and r["cell"] is not None]
        good = sum(checked(r) for r in group)
        print(f"dev models at {s:g}× in the UR10e cell: {good} of {len(group)} validated")


if __name__ == "__main__":
    main()
