"""How long the commands take, whole, as a user runs them: this tree against a
baseline tree, measured in the same run.

    python bench/commands.py --baseline SRC [--repeat N] [--model NAME]

For the model (default: examples/table), each tree runs, the two alternating,
``--repeat`` times (default 3; the median is reported):

    furniplan --help
    furniplan inspect MODEL --units mm
    furniplan plan MODEL --units mm --out DIR     (through bench/phase_shim.py)
    furniplan validate DIR/plan.json              (through bench/phase_shim.py)

each in a fresh interpreter, timed from before the process starts to its exit, in
wall seconds and in CPU seconds (its children's included: the figures are drawn in
forked processes), the CPU less swayed by other work on a shared machine.
The plan's wall seconds are set against its planning as the phase split counts
it: ``sequence + arms``, and all of planning (``sequence + grasps + staging +
arms + timing``). Prints the table (this tree's seconds, the baseline's, their
ratio: below 1, faster) and the targets (validate at most 2 s; the plan command at
most twice its sequence + arms); writes the records to bench/results/commands.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from validated import PLANNING, run

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
RESULTS = HERE / "results" / "commands.json"
LIMIT_S = 900.0


def children_cpu_s() -> float:
    """CPU seconds (user and system) of the children ended so far, theirs included."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def wall_s(src: Path, args: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of ``furniplan ARGS`` from the tree at ``src``, start to exit."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    t0, cpu0 = time.perf_counter(), children_cpu_s()
    p = subprocess.run([sys.executable, "-m", "furniplan.cli", *args], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=LIMIT_S, check=False)  # fmt: skip
    if p.returncode != 0:
        raise SystemExit(f"furniplan {' '.join(args)} ({src}) failed: {p.stderr[-2000:]}")
    return time.perf_counter() - t0, children_cpu_s() - cpu0


def shimmed(src: Path, args: list[str]) -> dict[str, Any]:
    """``validated.run`` of ``furniplan ARGS``, with the CPU seconds it took (``cpu_s``)."""
    cpu0 = children_cpu_s()
    out = run(src, args, LIMIT_S)
    if out["exit"] != 0:
        raise SystemExit(f"furniplan {' '.join(args)} ({src}) failed: {out['stderr']}")
    return {**out, "cpu_s": children_cpu_s() - cpu0}


def one_round(src: Path, model: Path) -> dict[str, float]:
    """One of each command from the tree at ``src``: seconds by measure."""
    out: dict[str, float] = {}
    out["help"], out["help: CPU"] = wall_s(src, ["--help"])
    out["inspect"], out["inspect: CPU"] = wall_s(src, ["inspect", str(model), "--units", "mm"])
    with tempfile.TemporaryDirectory() as tmp:
        plan = shimmed(src, ["plan", str(model), "--units", "mm", "--out", tmp])
        split = plan["phase_s"]
        out["plan"], out["plan: CPU"] = plan["wall_s"], plan["cpu_s"]
        out["plan: sequence + arms"] = split.get("sequence", 0.0) + split.get("arms", 0.0)
        out["plan: all planning"] = sum(split.get(k, 0.0) for k in PLANNING)
        out["plan: outputs"] = split.get("outputs", 0.0)
        out["plan: other"] = split.get("other", 0.0)
        checked = shimmed(src, ["validate", str(Path(tmp) / "plan.json")])
        out["validate"], out["validate: CPU"] = checked["wall_s"], checked["cpu_s"]
        out["validate: load"] = checked["phase_s"].get("load", 0.0)
        out["validate: replay"] = checked["phase_s"].get("validation", 0.0)
        out["validate: other"] = checked["phase_s"].get("other", 0.0)
    return out


def medians(rounds: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in rounds) for k in rounds[0]}


def table(here: dict[str, float], base: dict[str, float]) -> str:
    lines = [f"{'measure':<24} {'this tree':>10} {'baseline':>10} {'ratio':>7}"]
    for k, v in here.items():
        ratio = v / base[k] if base[k] > 0 else float("nan")
        lines.append(f"{k:<24} {v:>9.2f}s {base[k]:>9.2f}s {ratio:>7.2f}")
    return "\n".join(lines)


def targets(here: dict[str, float]) -> list[str]:
    per_planning = here["plan"] / max(here["plan: sequence + arms"], 1e-9)
    per_all = here["plan"] / max(here["plan: all planning"], 1e-9)
    return [
        f"validate at most 2 s: {here['validate']:.2f} s "
        f"({'met' if here['validate'] <= 2.0 else 'NOT met'})",
        f"plan at most 2x its sequence + arms: {per_planning:.2f}x "
        f"({'met' if per_planning <= 2.0 else 'NOT met'}); "
        f"{per_all:.2f}x all of its planning",
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="SRC", required=True, type=Path,
                        help="the src folder of the tree to compare with")  # fmt: skip
    parser.add_argument("--repeat", type=int, default=3, help="rounds per tree (3)")
    parser.add_argument("--model", default="table", help="a folder of examples/ (table)")
    args = parser.parse_args()
    model = REPO / "examples" / args.model
    trees = {"here": REPO / "src", "baseline": args.baseline.resolve()}
    rounds: dict[str, list[dict[str, float]]] = {k: [] for k in trees}
    for i in range(args.repeat):
        for name, src in trees.items():  # alternating, so both see the same machine
            rounds[name].append(one_round(src, model))
            print(f"round {i + 1}/{args.repeat}: {name} done", file=sys.stderr)
    here, base = medians(rounds["here"]), medians(rounds["baseline"])
    print(table(here, base))
    print("\n".join(targets(here)))
    record: dict[str, Any] = {"model": args.model, "repeat": args.repeat, "rounds": rounds,
                              "median": {"here": here, "baseline": base}}  # fmt: skip
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
