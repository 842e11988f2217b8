"""Real furniture end to end: the IKEA dev set and the ASAP beam, planned or refused.

    python bench/real.py [--only NAME ...] [--jobs N] [--seq-timeout S] [--arm-timeout S]
                         [--no-arms] [--out FILE]

Each model runs in its own subprocess (``--worker``) with a hard time limit:
load, the disassembly sequence (default strategy; orientation "as-is", then
"auto" when as-is has no plan), the independent disassembly checker
(tests/checkers), the reach report, both arms (``furniplan.pipeline.plan_arms``,
as ``furniplan plan`` runs them) and the MuJoCo replay
(``furniplan.sim.validate_plan``). The worker reports each stage as it
finishes, so a stage cut off by the time limit is named. When a model is out
of the UR5's reach, a copy scaled down by halves (the loaded assembly's
meshes scaled about the floor centre, written as STLs in metres to a
temporary folder) is planned too, until it fits or three halvings fail. When
a part has no face wide enough for the 30 mm cup, the model is planned again
with a 20 mm one. Nothing depends on a model's name.

Writes docs/real-furniture.md (generated; do not edit by hand) and
bench/results/real.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = REPO.parent / "shared" / "data"
DOC = REPO / "docs" / "real-furniture.md"
RESULTS = HERE / "results" / "real.json"
MARK = "@@real@@ "  # prefixes the worker's result lines; the planners may print too
SCALES = (0.5, 0.25, 0.125)
# Models refused because their faces are too narrow for the default 30 mm cup are
# planned again with this one (``--cup``): a second row, the first one kept.
SMALL_CUP_MM = 20.0
MAX_DETAILS = 6


# ---------------------------------------------------------------- cases


def cases() -> list[dict[str, Any]]:
    """Every model found under the shared data folder, with the units it is stored in."""
    found = []
    ikea = DATA / "ikea-dev"
    if ikea.is_dir():
        found += [
            {"name": p.name, "path": str(p), "units": "m"}
            for p in sorted(ikea.iterdir())
            if p.is_dir()
        ]
    beam = DATA / "asap-beam"
    if beam.is_dir():
        found.append({"name": "asap-beam", "path": str(beam), "units": "cm"})
    return found


# ---------------------------------------------------------------- worker


def _emit(stage: str, **fields: Any) -> None:
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(MARK + json.dumps({"stage": stage, "peak_rss_mb": rss_mb, **fields}), flush=True)


def _no_plan_text(err: Exception) -> tuple[str, list[str]]:
    reason = getattr(err, "reason", str(err).splitlines()[0] if str(err) else type(err).__name__)
    details = list(getattr(err, "details", ()))
    return reason, details


def write_scaled(assembly: Any, factor: float, folder: Path) -> Path:
    """Write ``assembly``'s parts scaled by ``factor`` about the floor centre (STL, metres)."""
    folder.mkdir(parents=True, exist_ok=True)
    for part in assembly.parts:
        mesh = part.world_mesh
        mesh.apply_scale(factor)  # the world origin is the floor centre: stays on the floor
        mesh.export(folder / f"{part.name}.stl")
    return folder


def _sequence(assembly: Any, contacts: Any, timeout_s: float) -> tuple[Any, str]:
    """The sequence plan and its orientation; tries "as-is", then "auto"."""
    from furniplan.config import PlanConfig
    from furniplan.errors import NoPlanPossible, PlanningTimeout
    from furniplan.sequence.planner import plan_disassembly

    for orientation in ("as-is", "auto"):
        t0 = time.perf_counter()
        try:
            plan = plan_disassembly(
                assembly,
                PlanConfig(orientation=orientation, timeout_s=timeout_s),
                contacts=contacts,
            )
        except (NoPlanPossible, PlanningTimeout) as err:
            reason, details = _no_plan_text(err)
            _emit(
                "sequence",
                orientation=orientation,
                ok=False,
                kind="timeout" if isinstance(err, PlanningTimeout) else "no plan",
                time_s=time.perf_counter() - t0,
                reason=reason,
                details=details[:MAX_DETAILS],
            )
            continue
        _emit(
            "sequence",
            orientation=orientation,
            ok=True,
            time_s=time.perf_counter() - t0,
            order=list(plan.assembly_order),
        )
        return plan, orientation
    return None, ""


def _seen(assembly: Any, plan: Any) -> Any:
    """``assembly`` as the plan has it: turned onto its resting pose for orientation "auto"."""
    import numpy as np

    from furniplan.sequence.orientation import rotate_assembly

    if np.allclose(plan.T_world_assembly, np.eye(4)):
        return assembly
    return rotate_assembly(assembly, plan.T_world_assembly)


def _check(assembly: Any, plan: Any) -> None:
    sys.path.insert(0, str(REPO / "tests"))
    from checkers.disassembly import check_disassembly

    t0 = time.perf_counter()
    errors = check_disassembly(assembly, plan)  # applies plan.T_world_assembly itself
    _emit("check", ok=not errors, time_s=time.perf_counter() - t0, errors=errors[:MAX_DETAILS])


def _reach(assembly: Any, plan: Any) -> bool:
    from furniplan.assembly.reach import check_part_distance
    from furniplan.errors import NoPlanPossible
    from furniplan.robot.workcell import default_workcell

    workcell = default_workcell()
    seen = _seen(assembly, plan)
    size = [float(x) for x in (seen.bounds[1] - seen.bounds[0])]
    try:
        check_part_distance(seen, plan, workcell)
    except NoPlanPossible as err:
        _emit("reach", ok=False, reason=err.reason, size_m=size, reach_m=workcell.tcp_reach_m)
        return False
    _emit("reach", ok=True, size_m=size, reach_m=workcell.tcp_reach_m)
    return True


def _arms_and_sim(
    assembly: Any, contacts: Any, plan: Any, orientation: str, timeout_s: float, cup_mm: float
) -> str:
    """Plan both arms (in the next resting pose too, for orientation "auto", as the CLI
    does) and replay the plan; "far" when a part is out of reach, "narrow" when the
    cup fits on no face of a part, else ""."""
    from furniplan.config import PlanConfig
    from furniplan.errors import NoPlanPossible, PlanningTimeout
    from furniplan.pipeline import plan_arms
    from furniplan.sequence.orientation import pose_name

    _emit("arms-start")
    t0 = time.perf_counter()
    config = PlanConfig(orientation=orientation, timeout_s=timeout_s, cup_diameter_m=cup_mm * 1e-3)
    try:
        full = plan_arms(assembly, plan, config, contacts)
    except (NoPlanPossible, PlanningTimeout) as err:
        reason, details = _no_plan_text(err)
        _emit("arms", ok=False, time_s=time.perf_counter() - t0, reason=reason, details=details)
        if "out of reach" in reason:
            return "far"
        return "narrow" if "too narrow for the" in reason else ""
    pose = pose_name(full.disassembly.T_world_assembly)
    _emit("arms", ok=True, time_s=time.perf_counter() - t0, steps=len(full.steps), pose=pose)
    if full.disassembly is not plan:
        _check(assembly, full.disassembly)
    _emit("sim-start")
    t0 = time.perf_counter()
    from furniplan.sim import validate_plan

    seen = _seen(assembly, full.disassembly)
    report = validate_plan(full, seen)
    problems = [str(x) for x in (*report.errors, *report.collisions, *report.limit_violations)]
    problems += [str(p) for p in report.pose_errors if not p.ok]
    _emit("sim", ok=bool(report.ok), time_s=time.perf_counter() - t0, problems=problems[:6])
    return ""


def _plan_one(
    path: Path, units: str, args: argparse.Namespace, label: str, cup_mm: float = 30.0
) -> str:
    """Every stage for one blueprint: "far" when it is out of reach (a smaller copy may
    plan), "narrow" when a part has no face for the cup (a smaller cup may), else ""."""
    from furniplan.blueprint import load_assembly
    from furniplan.errors import BlueprintError
    from furniplan.geometry.contacts import analyse_contacts

    t0 = time.perf_counter()
    try:
        assembly = load_assembly(path, units=units)
    except BlueprintError as err:
        _emit("load", ok=False, case=label, reason=str(err))
        return ""
    contacts = analyse_contacts(assembly)
    overlaps = [c for c in contacts.contacts if c.overlap_m > 0.0]
    _emit(
        "load",
        ok=True,
        case=label,
        parts=len(assembly.parts),
        time_s=time.perf_counter() - t0,
        size_m=[float(x) for x in (assembly.bounds[1] - assembly.bounds[0])],
        overlaps=len(overlaps),
        deepest_overlap_mm=max((c.overlap_m * 1e3 for c in overlaps), default=0.0),
        warnings=list(assembly.warnings + contacts.warnings),
    )
    plan, orientation = _sequence(assembly, contacts, args.seq_timeout)
    if plan is None:
        return ""
    _check(assembly, plan)
    if not _reach(assembly, plan):
        return "far"
    if not args.no_arms:
        return _arms_and_sim(assembly, contacts, plan, orientation, args.arm_timeout, cup_mm)
    return ""


def worker(args: argparse.Namespace) -> None:
    case = json.loads(args.worker)
    try:
        outcome = _plan_one(Path(case["path"]), case["units"], args, case["name"])
        if outcome == "narrow":
            label = f"{case['name']} ({SMALL_CUP_MM:g} mm cup)"
            _plan_one(Path(case["path"]), case["units"], args, label, SMALL_CUP_MM)
        if outcome == "far":
            from furniplan.blueprint import load_assembly

            assembly = load_assembly(Path(case["path"]), units=case["units"])
            with tempfile.TemporaryDirectory() as tmp:
                for factor in SCALES:
                    folder = write_scaled(assembly, factor, Path(tmp) / f"x{factor:g}")
                    label = f"{case['name']} ×{factor:g}"
                    if _plan_one(folder, "m", args, label) != "far":
                        break
    except Exception as exc:  # reported as the case's result; the bench goes on
        _emit("crash", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())


# ---------------------------------------------------------------- parent


def run_case(case: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    limit = 2 * args.seq_timeout + args.arm_timeout + args.sim_timeout + 120.0
    if not args.no_arms:  # the scaled copies, or the smaller cup's run
        limit += len(SCALES) * (args.arm_timeout + args.sim_timeout) + 2 * args.seq_timeout
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(case)]
    cmd += ["--seq-timeout", str(args.seq_timeout), "--arm-timeout", str(args.arm_timeout)]
    cmd += ["--no-arms"] if args.no_arms else []
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO, env=env
    )
    killed = threading.Event()

    def kill() -> None:
        killed.set()
        proc.kill()

    timer = threading.Timer(limit, kill)
    timer.start()
    records: list[dict[str, Any]] = []
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith(MARK):
            records.append(json.loads(line[len(MARK) :]))
    stderr = proc.stderr.read() if proc.stderr is not None else ""
    proc.wait()
    timer.cancel()
    wall = time.perf_counter() - t0
    print(f"{case['name']}: {len(records)} stages in {wall:.0f} s", file=sys.stderr, flush=True)
    return {
        "case": case,
        "records": records,
        "killed_after_s": limit if killed.is_set() else None,
        "returncode": proc.returncode,
        "stderr_tail": stderr[-2000:],
        "wall_s": wall,
    }


def _split(records: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    """The records of each blueprint planned (the model, then any scaled copies)."""
    runs: list[list[dict[str, Any]]] = []
    for r in records:
        if r["stage"] == "load":
            runs.append([])
        if runs:
            runs[-1].append(r)
        elif r["stage"] == "crash":
            runs.append([r])
    return runs


def _fmt_s(x: float | None) -> str:
    return "" if x is None else f"{x:.1f}"


def _clean(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _row(run: list[dict[str, Any]], cut: str | None, args: argparse.Namespace) -> dict[str, str]:
    """One table row for one blueprint's records; ``cut`` says what a kill interrupted."""
    by: dict[str, list[dict[str, Any]]] = {}
    for r in run:
        by.setdefault(r["stage"], []).append(r)
    load = by.get("load", [{}])[0]
    row = {
        "model": load.get("case", "?"),
        "parts": str(load.get("parts", "")),
        "result": "",
        "sequence": "",
        "arms": "",
        "validation": "",
        "reason": "",
    }
    if "crash" in by:
        row["result"] = "error"
        row["reason"] = _clean(by["crash"][0]["error"])[:300]
    if not load.get("ok", False):
        row["result"] = row["result"] or "refused (input)"
        row["reason"] = row["reason"] or _clean(load.get("reason", "not loaded"))
        return row
    seqs = by.get("sequence", [])
    seq_ok = next((s for s in seqs if s["ok"]), None)
    row["sequence"] = " + ".join(f"{_fmt_s(s['time_s'])} ({s['orientation']})" for s in seqs)
    failures = [s for s in seqs if not s["ok"]]
    if seq_ok is None:
        if cut is not None:
            row["result"] = "not finished"
            row["reason"] = f"sequence planning cut off after the {cut}"
            return row
        row["result"] = "no plan (sequence)"
        row["reason"] = "; ".join(
            f"{s['orientation']}: {_clean(s['reason'])}"
            + (" — " + "; ".join(_clean(d) for d in s["details"][:3]) if s["details"] else "")
            for s in failures
        )
        row["arms"] = row["validation"] = "not run: no sequence"
        return row
    check = by.get("check", [{}])[-1]  # the sequence the arms planned, when they changed it
    checked = "checked" if check.get("ok") else f"checker: {'; '.join(check.get('errors', []))}"
    reach = by.get("reach", [{}])[0]
    if not reach.get("ok", True):
        row["result"] = f"sequence planned ({checked}); out of reach"
        row["reason"] = (
            _clean(reach["reason"])
            + " — size "
            + " × ".join(f"{x:.2f}" for x in reach["size_m"])
            + " m"
        )
        row["arms"] = row["validation"] = "not run: out of reach"
        return row
    if args.no_arms:
        row["result"] = f"sequence planned ({checked})"
        row["arms"] = row["validation"] = "not run: --no-arms"
        return row
    arms = by.get("arms")
    if arms is None:
        row["result"] = f"sequence planned ({checked}); arms not finished"
        row["arms"] = f"not run: cut off after {args.arm_timeout:.0f} s" if cut else "not run"
        row["validation"] = "not run: no arm plan"
        if cut:
            row["reason"] = f"two-arm planning did not finish in the time limit ({cut})"
        return row
    a = arms[0]
    row["arms"] = _fmt_s(a["time_s"])
    if not a["ok"]:
        far = "; out of reach" if "out of reach" in a["reason"] else ""
        row["result"] = f"sequence planned ({checked}); no arm plan{far}"
        row["reason"] = _clean(a["reason"])[:600]
        row["validation"] = "not run: no arm plan"
        return row
    sim = by.get("sim")
    if sim is None:
        row["result"] = f"planned ({checked})"
        row["validation"] = "not run: replay cut off" if cut else "not run"
        return row
    s = sim[0]
    row["result"] = f"planned ({checked}; {a['pose']})"
    row["validation"] = (
        f"ok ({_fmt_s(s['time_s'])} s)"
        if s["ok"]
        else "FAILED: " + "; ".join(_clean(p) for p in s["problems"][:3])
    )
    return row


def write_doc(results: list[dict[str, Any]], args: argparse.Namespace) -> str:
    rows = []
    notes = []
    for res in results:
        runs = _split(res["records"])
        if not runs:
            rows.append(
                {
                    "model": res["case"]["name"],
                    "parts": "",
                    "result": "error",
                    "sequence": "",
                    "arms": "",
                    "validation": "",
                    "reason": _clean(res["stderr_tail"])[-300:] or "the worker reported nothing",
                }
            )
            continue
        for k, run in enumerate(runs):
            cut = None
            if res["killed_after_s"] is not None and k == len(runs) - 1:
                cut = f"{res['killed_after_s']:.0f} s limit"
            rows.append(_row(run, cut, args))
            load = run[0]
            if load.get("ok") and load.get("overlaps"):
                notes.append(
                    f"- {load['case']}: {load['overlaps']} part pairs overlap in the model "
                    f"(deepest {load['deepest_overlap_mm']:.1f} mm); allowed, never deepened."
                )
    header = (
        "model",
        "parts",
        "result",
        "sequence (s)",
        "arms (s)",
        "validation",
        "reason if none",
    )
    keys = ("model", "parts", "result", "sequence", "arms", "validation", "reason")
    lines = [
        "# Real furniture: planned or refused",
        "",
        "Generated by `bench/real.py`; do not edit by hand. Rerun with",
        "`.venv/bin/python bench/real.py`.",
        "",
        f"Run on {time.strftime('%Y-%m-%d %H:%M')}: sequence planner default strategy, "
        f"timeout {args.seq_timeout:.0f} s per orientation (as-is, then auto when as-is has "
        f"no plan); two-arm planner timeout {args.arm_timeout:.0f} s; MuJoCo replay "
        "`validate_plan` (collisions, joint limits, final poses). Each model runs in its own "
        "subprocess with a hard time limit. `checked` means the independent disassembly "
        "checker (tests/checkers/disassembly.py) passed the sequence. Rows `×f` are copies "
        "scaled by f, planned because the model (or a part's grasp) is out of the UR5's reach; "
        f"rows `({SMALL_CUP_MM:g} mm cup)` plan the model again with `--cup {SMALL_CUP_MM:g}`, "
        "because a part had no face wide enough for the default 30 mm cup. With orientation "
        "auto the arms try the next resting pose when they find no plan in the first.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    lines += ["| " + " | ".join(r[k] for k in keys) + " |" for r in rows]
    lines += ["", "## Overlaps already in the models", "", *(notes or ["- none"]), ""]
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text("\n".join(lines))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="model names to run (default: all)")
    parser.add_argument("--jobs", type=int, default=2, help="models planned at once")
    parser.add_argument("--seq-timeout", type=float, default=120.0)
    parser.add_argument("--arm-timeout", type=float, default=300.0)
    parser.add_argument("--sim-timeout", type=float, default=300.0)
    parser.add_argument("--no-arms", action="store_true", help="sequence and reach only")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args)
        return
    todo = [c for c in cases() if not args.only or c["name"] in args.only]
    if not todo:
        sys.exit(f"no models found under {DATA}")
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda c: run_case(c, args), todo))
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1))
    print(write_doc(results, args))


if __name__ == "__main__":
    main()
