"""A validated plan: this tree against a baseline tree, measured in the same run.

    python bench/validated.py --baseline SRC [--only NAME ...] [--timeout S] [--first-run]

For the three examples and the 12 IKEA dev models (read in place from the
shared data folder, skipped when absent), with default options, each tree runs
the real commands in subprocesses, as a user would, the two trees alternating
case by case:

    furniplan plan CASE --units U --out DIR --timeout S
    furniplan validate DIR/plan.json              (for a plan)

each through ``bench/phase_shim.py``, which splits both trees' wall seconds into
the same phases (load, contacts, sequence, grasps, staging, arms, timing,
outputs, validation, and other: imports among it). Each tree first plans the
box once, unmeasured, so neither pays for filling its kernels' cache. A cell is
this tree's seconds with, in brackets, their ratio to the baseline's (below 1:
faster); the plan's CPU seconds (its subprocesses' too) beside its wall seconds,
less swayed by other work on a shared machine; samples are the replay's, this
tree's / the baseline's.

``--first-run`` also times the first plan of the table after an install
against the second, in an empty numba cache: this tree after its install's
warm-up (``python -m furniplan.warm``, timed too), the baseline without one.

Prints the table and the issue's targets; writes the records to
bench/results/validated.json.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
EXAMPLES = REPO / "examples"
IKEA = REPO.parent / "shared" / "data" / "ikea-dev"
RESULTS = HERE / "results" / "validated.json"
SHIM = HERE / "phase_shim.py"
PHASES = ("load", "contacts", "sequence", "grasps", "staging", "arms", "timing", "outputs",
          "other")  # fmt: skip
PLANNING = ("sequence", "grasps", "staging", "arms", "timing")
GRACE_S = 120.0  # past a command's own --timeout, it is killed


def cases() -> list[tuple[str, Path, str]]:
    """(name, folder, units): the examples, then the dev models found."""
    found = [(n, EXAMPLES / n, "mm") for n in ("box", "table", "bookshelf")]
    if IKEA.is_dir():
        found += [(p.name, p, "m") for p in sorted(IKEA.iterdir()) if p.is_dir()]
    return found


def run(src: Path, args: list[str], limit_s: float, env: dict[str, str] | None = None) -> dict:
    """``furniplan ARGS`` from the tree at ``src`` through the shim: exit code, wall
    seconds, the split and the output (exit None: killed at ``limit_s``)."""
    with tempfile.TemporaryDirectory() as tmp:
        split_file = Path(tmp) / "split.json"
        cmd = [sys.executable, str(SHIM), str(split_file), *args]
        full_env = {**os.environ, **(env or {}), "PYTHONPATH": str(src)}
        t0, cpu0 = time.perf_counter(), _children_cpu_s()
        try:
            p = subprocess.run(cmd, cwd=REPO, env=full_env, capture_output=True, text=True,
                               timeout=limit_s, check=False)  # fmt: skip
            code, out, err = p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired:
            code, out, err = None, "", "killed"
        wall, cpu = time.perf_counter() - t0, _children_cpu_s() - cpu0
        split = json.loads(split_file.read_text())["phase_s"] if split_file.is_file() else {}
    if split:  # the phases as the shim saw them; "other" is the rest of the wall time
        split["other"] = max(0.0, wall - sum(v for k, v in split.items() if k != "other"))
    return {"exit": code, "wall_s": wall, "cpu_s": cpu, "phase_s": split,
            "stdout": out[-3000:], "stderr": err[-3000:]}  # fmt: skip


def _children_cpu_s() -> float:
    """CPU seconds of the waited-for subprocesses so far (theirs included): less swayed
    than wall seconds by other work on a shared machine."""
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def samples(validate: dict) -> int | None:
    found = re.search(r"\((\d+) samples", validate.get("stdout", ""))
    return int(found.group(1)) if found else None


def one_case(src: Path, folder: Path, units: str, timeout: float) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        plan = run(src, ["plan", str(folder), "--units", units, "--out", str(out),
                         "--timeout", f"{timeout:g}"], timeout + GRACE_S)  # fmt: skip
        rec: dict[str, Any] = {"plan": plan}
        if plan["exit"] == 0:
            rec["validate"] = run(src, ["validate", str(out / "plan.json")], 600 + GRACE_S)
    return rec


def _cell(here: float | None, base: float | None) -> str:
    if here is None:
        return "—"
    ratio = f"{here / base:.2f}" if base else "–"
    return f"{here:.1f} ({ratio})"


def _outcome(rec: dict[str, Any]) -> str:
    code = rec["plan"]["exit"]
    if code != 0:
        return "killed" if code is None else f"exit {code}"
    v = rec["validate"]["exit"]
    return "valid" if v == 0 else f"val {v}"


def table(records: dict[str, dict[str, Any]]) -> str:
    head = f"{'case':22} {'this':>6} {'base':>6} {'plan s':>13} {'plan CPU s':>13}" + "".join(
        f" {p[:9]:>13}" for p in PHASES) + f" {'valid. s':>13} {'samples':>15}"  # fmt: skip
    lines = [head]
    for name, rec in records.items():
        h, b = rec["this"], rec["base"]
        hp, bp = h["plan"]["phase_s"], b["plan"]["phase_s"]
        hv, bv = h.get("validate", {}), b.get("validate", {})
        val_h = hv.get("phase_s", {}).get("validation")
        val_b = bv.get("phase_s", {}).get("validation")
        row = f"{name:22} {_outcome(h):>6} {_outcome(b):>6} "
        row += f"{_cell(h['plan']['wall_s'], b['plan']['wall_s']):>13}"
        row += f" {_cell(h['plan'].get('cpu_s'), b['plan'].get('cpu_s')):>13}"
        row += "".join(f" {_cell(hp.get(p), bp.get(p)):>13}" for p in PHASES)
        row += f" {_cell(val_h, val_b):>13} {samples(hv) or '—'!s:>7}/{samples(bv) or '—'!s:<7}"
        lines.append(row)
    return "\n".join(lines)


def targets(records: dict[str, dict[str, Any]], first: dict[str, Any] | None) -> list[str]:
    """The issue's targets, each with this tree's figures and whether it is met."""
    out = []
    table_rec = records.get("table", {}).get("this")
    if table_rec:
        p = table_rec["plan"]
        planning = sum(p["phase_s"].get(k, 0.0) for k in PLANNING)
        ratio = p["wall_s"] / planning if planning else float("inf")
        out.append(f"table: whole plan {p['wall_s']:.1f} s = {ratio:.2f}x its planning "
                   f"{planning:.1f} s (target <= 2x): {_met(ratio <= 2)}")  # fmt: skip
        v = table_rec.get("validate", {}).get("wall_s")
        if v is not None:
            out.append(
                f"table: validate {v:.1f} s (target <= 2 s): {'met' if v <= 2 else 'NOT met'}"
            )
    dev = {n: r["this"] for n, r in records.items() if r.get("dev")}
    if dev:
        slow = [n for n, r in dev.items() if r["plan"]["wall_s"] > 30]
        out.append(f"dev models planned or refused within 30 s: {len(dev) - len(slow)} of "
                   f"{len(dev)}" + (f" (over: {', '.join(slow)})" if slow else ""))  # fmt: skip
        vals = {n: r["validate"]["wall_s"] for n, r in dev.items() if "validate" in r}
        over = [n for n, s in vals.items() if s > 10]
        out.append(f"dev validations within 10 s: {len(vals) - len(over)} of {len(vals)}"
                   + (f" (over: {', '.join(over)})" if over else ""))  # fmt: skip
        total = sum(r["plan"]["wall_s"] for r in dev.values()) + sum(vals.values())
        out.append(f"all dev models with validation: {total / 60:.1f} min (target <= 5 min): "
                   f"{_met(total <= 300)}")  # fmt: skip
    if first:
        for tree in ("this", "base"):
            f = first[tree]
            ratio = f["first_s"] / f["second_s"]
            warm = (
                f" after a warm-up of {f['warm_s']:.0f} s in the install" if "warm_s" in f else ""
            )
            out.append(f"{tree}: first plan of the table {f['first_s']:.1f} s{warm}, second "
                       f"{f['second_s']:.1f} s: {ratio:.2f}x (target <= 1.5x)")  # fmt: skip
    return out


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def first_run(src: Path, warm: bool, timeout: float) -> dict[str, float]:
    """The first and second plan of the table in an empty numba cache (after the
    install's warm-up when ``warm``)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        out: dict[str, float] = {}
        if warm:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "furniplan.warm"], cwd=REPO, check=True,
                           env={**os.environ, **env, "PYTHONPATH": str(src)})  # fmt: skip
            out["warm_s"] = time.perf_counter() - t0
        args = ["plan", str(EXAMPLES / "table"), "--units", "mm", "--timeout", f"{timeout:g}"]
        out["first_s"] = run(src, args, timeout + GRACE_S, env)["wall_s"]
        out["second_s"] = run(src, args, timeout + GRACE_S, env)["wall_s"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="SRC", required=True, type=Path)
    parser.add_argument("--only", nargs="*", help="case names (default: all)")
    parser.add_argument("--timeout", type=float, default=300.0, help="plan --timeout (300)")
    parser.add_argument("--first-run", action="store_true", help="also time a first run")
    args = parser.parse_args()
    trees = {"this": REPO / "src", "base": args.baseline}
    for src in trees.values():  # fill each tree's kernel cache, unmeasured
        run(src, ["plan", str(EXAMPLES / "box"), "--units", "mm"], 900)
    records: dict[str, dict[str, Any]] = {}
    for name, folder, units in cases():
        if args.only and name not in args.only:
            continue
        records[name] = {"dev": folder.parent == IKEA}
        for tree, src in trees.items():
            records[name][tree] = one_case(src, folder, units, args.timeout)
        print(f"{name}: this {_outcome(records[name]['this'])} "
              f"{records[name]['this']['plan']['wall_s']:.1f} s, base "
              f"{_outcome(records[name]['base'])} {records[name]['base']['plan']['wall_s']:.1f} s",
              file=sys.stderr, flush=True)  # fmt: skip
    first = None
    if args.first_run:
        first = {t: first_run(src, t == "this", args.timeout) for t, src in trees.items()}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"records": records, "first_run": first}, indent=1))
    print(table(records))
    print()
    print("\n".join(targets(records, first)))


if __name__ == "__main__":
    main()
