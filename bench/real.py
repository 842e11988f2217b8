"""Real furniture end to end: the IKEA dev set and the ASAP beam, one column per tool.

    python bench/real.py [--only NAME ...] [--settings KEY ...] [--jobs N] [--timeout S] [--keep]

For every model under the shared data folder and every tool setting (suction
with a 30 mm and a 20 mm cup, both arms with a 2F-85 or a 2F-140, and one
suction arm, with either cup, with one 2F-85 arm both ways round) the bench runs the real
command line in a subprocess, as a user would:

    python -m furniplan.cli plan MODEL --units U --tool T [--cup MM] --json --out DIR --timeout S
    python -m furniplan.cli validate DIR/plan.json --json

and, for a plan, the independent disassembly checker (furniplan.check) on the
plan's sequence, in a subprocess of its own (``--check DIR/plan.json``).
Orientation is the command's default (auto). The units are those the data
folder stores the model in; nothing depends on a model's name.

Writes docs/real-furniture.md (generated; do not edit by hand) and
bench/results/real.json (the raw records), both after every finished run, so
a run cut short still leaves what it finished. Each cell's split of wall
seconds per phase (the ``phase_s`` of both commands' ``--json``) is printed
as it finishes, and as one table at the end.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from furniplan.cli.exit_codes import ExitCode

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = REPO.parent / "shared" / "data"
DOC = REPO / "docs" / "real-furniture.md"
RESULTS = HERE / "results" / "real.json"

# Column key → (column title, the plan command's tool options).
SETTINGS: dict[str, tuple[str, list[str]]] = {
    "default": ("default (--tool auto)", []),
    "suction30": ("suction 30 mm", ["--tool", "suction", "--cup", "30"]),
    "suction20": ("suction 20 mm", ["--tool", "suction", "--cup", "20"]),
    "2f85": ("2f85", ["--tool", "2f85"]),
    "2f140": ("2f140", ["--tool", "2f140"]),
    "A=suction,B=2f85": ("A=suction,B=2f85", ["--tool", "A=suction,B=2f85", "--cup", "30"]),
    "A=2f85,B=suction": ("A=2f85,B=suction", ["--tool", "A=2f85,B=suction", "--cup", "30"]),
    "A=suction20,B=2f85": ("A=suction 20 mm,B=2f85", ["--tool", "A=suction,B=2f85", "--cup", "20"]),
    "A=2f85,B=suction20": ("A=2f85,B=suction 20 mm", ["--tool", "A=2f85,B=suction", "--cup", "20"]),
}
EXIT_KIND = {
    ExitCode.OK: "planned",
    ExitCode.INPUT: "bad input",
    ExitCode.NO_PLAN: "proven",
    ExitCode.TIMEOUT: "budget",
    ExitCode.INVALID: "invalid",
}
# Beyond the command's own --timeout, the subprocess is killed after this much more.
GRACE_S = 120.0
SHORT = 90  # characters of a refusal's reason in a table cell


# ---------------------------------------------------------------- cases


def cases() -> list[dict[str, Any]]:
    """Every model found under the shared data folder, with the units it is stored in."""
    found = []
    ikea = DATA / "ikea-dev"
    if ikea.is_dir():
        found += [
            {"name": p.name, "path": str(p), "units": "m", "set": "ikea"}
            for p in sorted(ikea.iterdir())
            if p.is_dir()
        ]
    beam = DATA / "asap-beam"
    if beam.is_dir():
        found.append({"name": "asap-beam", "path": str(beam), "units": "cm", "set": "beam"})
    return found


# ---------------------------------------------------------------- checker (subprocess)


def check_worker(plan_json: str) -> None:
    """Print the independent checker's verdict on the sequence in ``plan_json`` as JSON."""
    from furniplan.check import check_disassembly, check_two_arm_plan
    from furniplan.io.plan_files import load_plan_and_assembly

    t0 = time.perf_counter()
    plan, assembly = load_plan_and_assembly(Path(plan_json))
    if plan.disassembly is None:
        out = {"ok": False, "errors": ["the plan has no disassembly sequence"]}
    else:
        errors = check_disassembly(assembly, plan.disassembly)  # applies T_world_assembly
        if plan.steps:  # the arms too: reach, collisions, grasps, and a holder on every step
            errors += list(check_two_arm_plan(plan, assembly).problems)
        out = {"ok": not errors, "errors": errors[:6], "n_errors": len(errors)}
    out["time_s"] = time.perf_counter() - t0
    print(json.dumps(out), flush=True)


# ---------------------------------------------------------------- one run


def _run(cmd: list[str], limit_s: float) -> dict[str, Any]:
    """``cmd`` in a subprocess from the repository root, killed after ``limit_s``."""
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd, cwd=REPO, capture_output=True, text=True, timeout=limit_s, check=False
        )
        code, out, err, killed = proc.returncode, proc.stdout, proc.stderr, False
    except subprocess.TimeoutExpired as e:
        code, killed = None, True
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or "")
    return {
        "argv": cmd[2:],
        "exit": code,
        "killed": killed,
        "wall_s": time.perf_counter() - t0,
        "summary": _json_of(out),  # --json: the summary, or the refusal, with the split
        "stdout_tail": out[-4000:],
        "stderr": err[-20000:],
    }


def _reason(stderr: str) -> str:
    """The refusal the command printed: its last message, without the label."""
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    for i in range(len(lines) - 1, -1, -1):
        for label in ("No Plan Possible:", "no plan:", "error:", "not validated:"):
            if lines[i].startswith(label):
                return " ".join([lines[i][len(label) :].strip(), *lines[i + 1 :]])
    return " ".join(lines[-3:])


def _json_of(stdout: str) -> dict[str, Any] | None:
    start = stdout.find("{")
    if start < 0:
        return None
    try:
        return json.loads(stdout[start:])
    except json.JSONDecodeError:
        return None


def run_one(case: dict[str, Any], key: str, args: argparse.Namespace) -> dict[str, Any]:
    py = [sys.executable, "-m", "furniplan.cli"]
    rec: dict[str, Any] = {"model": case["name"], "set": case["set"], "setting": key}
    with tempfile.TemporaryDirectory(prefix="furniplan-real-") as tmp:
        out = Path(tmp) / "plan"
        cmd = [*py, "plan", case["path"], "--units", case["units"], *SETTINGS[key][1]]
        cmd += ["--json", "--out", str(out), "--timeout", f"{args.timeout:g}"]
        plan = _run(cmd, args.timeout + GRACE_S)
        rec["plan"] = plan
        if plan["killed"]:
            rec["outcome"] = "budget"
            rec["reason"] = (
                f"the plan command did not return within {args.timeout + GRACE_S:g} s "
                f"(--timeout {args.timeout:g}) and was killed"
            )
        elif plan["exit"] != 0:
            rec["outcome"] = EXIT_KIND.get(plan["exit"], f"exit {plan['exit']}")
            rec["reason"] = _reason(plan["stderr"])
        else:
            rec["outcome"] = "planned"
            plan_json = out / "plan.json"
            val = _run([*py, "validate", str(plan_json), "--json"], args.validate_timeout + GRACE_S)
            shown = (val["summary"] or {}).get("summary", val["stdout_tail"])
            val["reason"] = "" if val["exit"] == 0 else _reason(val["stderr"] + "\n" + shown)
            rec["validate"] = val
            chk = _run([sys.executable, str(Path(__file__).resolve()), "--check", str(plan_json)],
                       args.validate_timeout + GRACE_S)  # fmt: skip
            verdict = chk["summary"] if chk["exit"] == 0 else None
            rec["check"] = verdict or {
                "ok": False,
                "errors": [f"the checker did not finish: {_reason(chk['stderr'])}"],
            }
    print(
        f"{case['name']} / {key}: {rec['outcome']}"
        + (f", validate exit {rec['validate']['exit']}" if "validate" in rec else "")
        + f" ({rec['plan']['wall_s']:.0f} s; {split_text(rec)})",
        file=sys.stderr,
        flush=True,
    )
    return rec


# ---------------------------------------------------------------- where the time went


def _phases(run: dict[str, Any] | None) -> dict[str, float]:
    """The wall seconds per phase a command's ``--json`` reported ({} without one)."""
    summary = (run or {}).get("summary") or {}
    return summary.get("phase_s") or {}


def split_text(rec: dict[str, Any]) -> str:
    """A cell's split: plan and validation phases of at least 0.5 s, largest first."""
    phases = dict(_phases(rec["plan"]))
    phases["validation"] = _phases(rec.get("validate")).get("validation", 0.0)
    big = sorted(((s, n) for n, s in phases.items() if s >= 0.5), reverse=True)
    return ", ".join(f"{n} {s:.1f}" for s, n in big) or "no split reported"


def split_table(records: list[dict[str, Any]]) -> str:
    """Every cell's split, one line each: the plan's phases, then the validation's."""
    names = ("load", "contacts", "sequence", "grasps", "staging", "arms", "timing", "outputs",
             "other")  # fmt: skip
    head = f"{'model':24} {'setting':22} {'plan s':>7} " + " ".join(f"{n[:8]:>8}" for n in names)
    lines = [head + f" {'valid. s':>8} {'samples':>8}"]
    for r in sorted(records, key=lambda r: (r["model"], list(SETTINGS).index(r["setting"]))):
        phases, val = _phases(r["plan"]), (r.get("validate") or {}).get("summary") or {}
        cells = " ".join(f"{phases[n]:8.1f}" if n in phases else f"{'':>8}" for n in names)
        checked = f"{val['phase_s']['validation']:8.1f} {val['samples']:8d}" if val else ""
        lines.append(f"{r['model']:24} {r['setting']:22} {r['plan']['wall_s']:7.1f} {cells} "
                     + checked)  # fmt: skip
    return "\n".join(lines)


# ---------------------------------------------------------------- the page


def _clean(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _trunc(text: str) -> str:
    text = _clean(text)
    return text if len(text) <= SHORT else text[: SHORT - 1].rstrip() + "…"


def _short(text: str) -> str:
    """The gist of a refusal for a cell: from the last "part 'NAME': " on, when there is one."""
    text = _clean(text)
    starts = [m.start() for m in re.finditer(r"part '[^']+': ", text)]
    if starts and starts[-1] > 0:
        text = text[starts[-1] :]
    return _trunc(text)


def _problems(val: dict[str, Any]) -> list[str]:
    """The problems ``furniplan validate`` listed (its "- ..." lines, rewrapped)."""
    text = _clean(((val.get("summary") or {}).get("summary")) or val["stdout_tail"])
    body = re.split(r"unstable: \d+", text, maxsplit=1)[-1]
    body = body.split(" note: ")[0]
    return [p.strip() for p in body.split(" - ") if p.strip(" -")]


def validated(rec: dict[str, Any]) -> bool:
    return rec["outcome"] == "planned" and rec.get("validate", {}).get("exit") == 0


def cell(rec: dict[str, Any] | None) -> str:
    if rec is None:
        return "not run"
    secs = f"{rec['plan']['wall_s']:.0f} s"
    if rec["outcome"] == "planned":
        val = rec["validate"]
        sim = "MuJoCo ok"
        if val["exit"] != 0:
            first = _problems(val)[:1] or [_clean(val["reason"])]
            sim = f"MuJoCo FAILED (exit {val['exit']}): {_trunc(first[0])}"
        chk = "" if rec["check"].get("ok") else "; checker FAILED"
        return f"**planned** {secs}, {_held(rec)}, {sim}{chk}"
    if rec["outcome"] == "proven":
        return f"exit 2 proven ({secs}): {_short(rec['reason'])}"
    if rec["outcome"] == "budget":
        code = "killed" if rec["plan"]["killed"] else "exit 3"
        return f"{code} budget/time ({secs}): {_short(rec['reason'])}"
    return f"{rec['outcome']} ({secs}): {_short(rec['reason'])}"


def _held(rec: dict[str, Any]) -> str:
    """ "held 5/5": the steps after the first that an arm holds, of all of them; and the
    tools ``--tool auto`` picked."""
    s = rec["plan"]["summary"] or {}
    steps = s.get("steps") or []
    text = f"held {s.get('held_steps', 0)}/{max(0, len(steps) - 1)}"
    choice = s.get("tool_choice")
    return text + (f" ({choice['chosen']})" if choice else "")


def checked(rec: dict[str, Any]) -> bool:
    """Planned, validated and passed by the checkers (which ask of every step after the
    first a holder, or the proof that it needs none)."""
    return validated(rec) and bool(rec["check"].get("ok"))


def write_doc(records: list[dict[str, Any]], args: argparse.Namespace, wall_s: float) -> str:
    keys = [k for k in SETTINGS if k in args.settings]
    by = {(r["model"], r["setting"]): r for r in records}
    models = [
        c
        for c in cases()
        if not args.only or getattr(args, "keep", False) or c["name"] in args.only
    ]
    kept = (
        " Rows this run did not repeat are kept from the run before."
        if getattr(args, "keep", False)
        else ""
    )
    lines = [
        "# Real furniture: one column per tool",
        "",
        "Generated by `bench/real.py`; do not edit by hand. Rerun with",
        "`.venv/bin/python bench/real.py --jobs 1` (`--only NAME`, `--settings KEY` for a part).",
        "",
        f"Run on {time.strftime('%Y-%m-%d %H:%M')}, {wall_s / 60:.0f} min in all with "
        f"{args.jobs} job(s) at a time, on a machine shared with other work. Every cell is "
        "the real command line in a subprocess: `furniplan plan MODEL --units U --tool T "
        f"[--cup MM] --json --out DIR --timeout {args.timeout:g}` (orientation auto, the "
        "default; units as the data folder stores the model: metres for IKEA, cm for the "
        f"beam), then `furniplan validate DIR/plan.json` for a plan. **The plan timeout is "
        f"{args.timeout:g} s**"
        + (
            ", cut from the default 300 s so the whole run fits in about an hour; "
            "an `exit 3` cell may plan with more time."
            if args.timeout < 300
            else "."
        )
        + " Seconds in a cell are the plan command's wall time (loading included). "
        "`exit 2 proven`: the command proved No Plan Possible; `exit 3 budget/time`: no plan "
        "within the timeout or a sampling budget, not proven. A planned cell also ran the "
        "independent checkers (furniplan.check: the disassembly, and the two arms' "
        "motions with a holder on every step) on the plan; `checker FAILED` would say they "
        "rejected it. `held h/n`: the steps after the first that an arm holds; with "
        "`--tool auto`, the tools it picked. The command plans the model as given." + kept,
        "",
        "| model | " + " | ".join(SETTINGS[k][0] for k in keys) + " |",
        "|---|" + "---|" * len(keys),
    ]
    for c in models:
        lines.append(
            f"| {c['name']} | " + " | ".join(cell(by.get((c["name"], k))) for k in keys) + " |"
        )
    ikea = [c for c in models if c["set"] == "ikea"]
    n_ikea = sum(
        any(validated(by.get((c["name"], k), {"outcome": ""})) for k in keys) for c in ikea
    )
    beams = [c for c in models if c["set"] == "beam"]
    beam_ok = any(validated(by.get((c["name"], k), {"outcome": ""})) for c in beams for k in keys)
    totals = []
    for k in keys:
        recs = [by[(c["name"], k)] for c in ikea if (c["name"], k) in by]
        totals.append(f"{SETTINGS[k][0]}: {sum(checked(r) for r in recs)} of {len(recs)}")
    lines += [
        "",
        f"**With the best setting per model: {n_ikea} of {len(ikea)} IKEA models planned and "
        f"validated; beam: {'yes' if beam_ok else 'no'}.** Planned, validated and passed by "
        "the checkers (every step after the first held, or unheld with its proof), per "
        "setting: " + "; ".join(totals) + ".",
        "",
        "## Reasons in full",
        "",
    ]
    for c in models:
        recs = [by[(c["name"], k)] for k in keys if (c["name"], k) in by]
        notes = []
        for r in recs:
            title = SETTINGS[r["setting"]][0]
            if r["outcome"] != "planned":
                notes.append(f"- **{title}** ({cell_kind(r)}): {_clean(r['reason'])}")
            else:
                extra = []
                if r["validate"]["exit"] != 0:
                    found = _problems(r["validate"]) or [_clean(r["validate"]["reason"])]
                    extra.append("MuJoCo: " + "; ".join(p.lstrip("- ") for p in found))
                if not r["check"].get("ok"):
                    extra.append("checker: " + "; ".join(_clean(e) for e in r["check"]["errors"]))
                if extra:
                    notes.append(f"- **{title}** (planned): " + " — ".join(extra))
        if notes:
            lines += [f"### {c['name']}", "", *notes, ""]
    intro = "Wall seconds per phase of each cell's plan command, and of its validation:"
    lines += ["## Where the time went", "", intro, "", "```", split_table(records), "```", ""]
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text("\n".join(lines))
    return "\n".join(lines)


def cell_kind(rec: dict[str, Any]) -> str:
    if rec["outcome"] == "proven":
        return "exit 2, proven"
    if rec["outcome"] == "budget":
        return "killed" if rec["plan"]["killed"] else "exit 3, budget or time"
    return rec["outcome"]


# ---------------------------------------------------------------- main


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="model names to run (default: all)")
    parser.add_argument(
        "--settings", nargs="*", default=list(SETTINGS), choices=list(SETTINGS),
        help="tool settings (columns) to run (default: all)",
    )  # fmt: skip
    parser.add_argument("--jobs", type=int, default=1, help="runs at once (default 1)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per plan")
    parser.add_argument("--validate-timeout", type=float, default=600.0)
    parser.add_argument(
        "--render", action="store_true",
        help="only rewrite the page from bench/results/real.json (the options it was run with)",
    )  # fmt: skip
    parser.add_argument(
        "--keep", action="store_true",
        help="keep the saved results of the models and settings not run this time",
    )  # fmt: skip
    parser.add_argument("--check", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.check:
        check_worker(args.check)
        return
    if args.render:
        saved = json.loads(RESULTS.read_text())
        args = argparse.Namespace(**saved["args"])
        wall = saved.get("wall_s") or sum(
            r[k]["wall_s"] for r in saved["records"] for k in ("plan", "validate") if k in r
        )
        print(write_doc(saved["records"], args, wall))
        return
    todo = [c for c in cases() if not args.only or c["name"] in args.only]
    if not todo:
        sys.exit(f"no models found under {DATA}")
    jobs = [(c, k) for c in todo for k in SETTINGS if k in args.settings]
    records: list[dict[str, Any]] = []
    if args.keep and RESULTS.exists():
        rerun = {(c["name"], k) for c, k in jobs}
        saved_records = json.loads(RESULTS.read_text())["records"]
        records = [r for r in saved_records if (r["model"], r["setting"]) not in rerun]
    lock = threading.Lock()
    t0 = time.perf_counter()

    def one(job: tuple[dict[str, Any], str]) -> None:
        rec = run_one(job[0], job[1], args)
        with lock:
            records.append(rec)
            RESULTS.parent.mkdir(parents=True, exist_ok=True)
            wall = time.perf_counter() - t0
            saved = {"args": vars(args), "wall_s": wall, "records": records}
            RESULTS.write_text(json.dumps(saved, indent=1))
            write_doc(records, args, wall)

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        list(pool.map(one, jobs))
    print(write_doc(records, args, time.perf_counter() - t0))
    print("\nWhere the time went (wall seconds per phase, from --json):")
    print(split_table(records))


if __name__ == "__main__":
    main()
