"""``furniplan batch``: statuses, summary CSV, resuming, crashes, timeouts, Ctrl-C and Ray.

Crashes and hangs are injected with the batch's test-only hook: the
environment variables FURNIPLAN_TEST_CRASH / FURNIPLAN_TEST_CRASH_ONCE /
FURNIPLAN_TEST_HANG name the assemblies whose worker kills itself (SIGSEGV,
on every try or the first) or sleeps forever. Stopping a batch:
``test_batch_lifetimes.py``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import pytest
from fixtures_geometry import block_behind_window, sealed_in_box
from rich.console import Console

from furniplan.batch import (
    CSV_FIELDS,
    PHASE_FIELDS,
    BatchSettings,
    LocalRunner,
    RayRunner,
    Task,
    find_assemblies,
    is_done,
    make_jobs,
    read_csv,
    run_batch,
    run_task,
    save,
)
from furniplan.cli import add_batch_parser, batch_command, batch_main, reclaim_path_from_ray
from furniplan.errors import BlueprintError, ConfigError
from furniplan.io import read_plan
from furniplan.models import bookshelf_options_for_parts, write_model

PARTS = {"box": 6, "table": 9, "shelf": 5}
NO_ARMS_60 = BatchSettings(arms=False, timeout_s=60.0)  # sequences only, a minute each
NO_ARMS_8 = BatchSettings(arms=False, timeout_s=8.0)  # long enough for all but a hang


def _quiet() -> Console:
    return Console(file=open(os.devnull, "w"), width=200)  # noqa: SIM115 - lives with the test


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Generated box, table and 5-part bookshelf (mm), a bad STL and a part sealed in a box."""
    root = tmp_path_factory.mktemp("inputs")
    write_model("box", root / "box")
    write_model("table", root / "table")
    shelf: dict[str, Any] = bookshelf_options_for_parts(PARTS["shelf"])
    write_model("bookshelf", root / "shelf", **shelf)
    (root / "bad").mkdir()
    (root / "bad" / "panel.stl").write_bytes(b"not a mesh")
    sealed = root / "sealed"
    sealed.mkdir()
    for part in sealed_in_box().parts:
        mesh = part.mesh.copy().apply_transform(part.T_world_part)
        mesh.apply_scale(1000.0)  # mm, like the generated models
        mesh.export(sealed / f"{part.name}.stl")
    return root


def _statuses(out: Path) -> dict[str, str]:
    return {row["name"]: row["status"] for row in read_csv(out / "summary.csv")}


def test_discovery_names_and_units(inputs: Path, tmp_path: Path) -> None:
    (tmp_path / "a" / "box").mkdir(parents=True)
    (tmp_path / "b" / "deeper" / "box").mkdir(parents=True)
    for d in (tmp_path / "a" / "box", tmp_path / "b" / "deeper" / "box"):
        (d / "p.stl").write_bytes((inputs / "box" / "bottom.stl").read_bytes())
    asap = tmp_path / "asap"
    asap.mkdir()
    (asap / "config.json").write_text("{}")
    found = find_assemblies([tmp_path, inputs / "box"])
    assert found == [
        (tmp_path / "a" / "box").resolve(),
        (tmp_path / "asap").resolve(),
        (tmp_path / "b" / "deeper" / "box").resolve(),
        (inputs / "box").resolve(),
    ]
    jobs = make_jobs(found, units="auto")
    names = [j.name for j in jobs]
    assert len(set(names)) == len(names)
    assert all(n.startswith("box-") for n in names if n != "asap")
    # A name depends on its path alone: the same in another run.
    assert [j.name for j in make_jobs(found, units="auto")] == names
    assert {j.name: j.units for j in jobs}["asap"] == "cm"
    assert {j.units for j in make_jobs(found, units="mm")} == {"mm"}
    with pytest.raises(BlueprintError, match="no such"):
        find_assemblies([tmp_path / "missing"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(BlueprintError, match="no assembly found"):
        find_assemblies([tmp_path / "empty"])


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_batch_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["batch", *argv])


def test_parser_and_ray_address(inputs: Path, tmp_path: Path) -> None:
    a = _parse(str(inputs), "--out", str(tmp_path), "--no-arms", "--workers", "3")
    assert a.paths == [inputs] and a.no_arms and a.workers == 3 and a.ray is None
    assert a.timeout == 300.0 and a.units == "auto"
    assert _parse(str(inputs), "--out", "o", "--ray").ray == "local"
    assert _parse(str(inputs), "--out", "o", "--ray", "ray://head:10001").ray == "ray://head:10001"
    with pytest.raises(ConfigError, match="at least one PATH"):
        batch_command(_parse("--out", str(tmp_path)), _quiet())
    with pytest.raises(SystemExit):  # refused where parsed (tests/cli/test_cli_options.py)
        _parse(str(inputs), "--out", str(tmp_path), "--workers", "0")
    # "--ray PATH": argparse hands the folder to --ray; the command takes it back as a PATH.
    a = _parse("--ray", str(inputs / "bad"), "--out", str(tmp_path))
    assert a.paths == [] and a.ray == str(inputs / "bad")
    reclaim_path_from_ray(a)
    assert a.paths == [inputs / "bad"] and a.ray == "local"
    a = _parse(str(inputs), "--out", str(tmp_path), "--ray", "auto")
    reclaim_path_from_ray(a)
    assert a.paths == [inputs] and a.ray == "auto"


def test_batch_statuses_csv_and_resume(
    inputs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = [str(inputs), "--out", str(out), "--workers", "2", "--no-arms", "--timeout", "60"]
    assert batch_main(args) == 0
    printed = capsys.readouterr().out
    assert "5 assemblies" in printed

    rows = read_csv(out / "summary.csv")
    assert tuple(rows[0]) == CSV_FIELDS + PHASE_FIELDS
    by_name = {r["name"]: r for r in rows}
    assert [r["name"] for r in rows] == ["bad", "box", "sealed", "shelf", "table"]
    assert _statuses(out) == {
        "bad": "bad-input",
        "box": "planned",
        "sealed": "no-plan",
        "shelf": "planned",
        "table": "planned",
    }
    for name, n in PARTS.items():
        row = by_name[name]
        assert int(row["parts"]) == n
        assert int(row["nodes"]) >= n
        assert float(row["sequence_s"]) > 0.0 and float(row["total_s"]) >= float(row["sequence_s"])
        assert row["arm_s"] == "" and row["reason"] == ""
        # Where the task's time went: every phase, adding up to its wall time.
        phases = {f: float(row[f]) for f in PHASE_FIELDS}
        assert phases["time_load_s"] > 0.0 and phases["time_sequence_s"] > 0.0
        assert phases["time_arms_s"] == 0.0
        assert sum(phases.values()) == pytest.approx(float(row["total_s"]), abs=0.02)
        plan = read_plan(out / name / "plan.json")
        assert plan.status == "planned" and plan.disassembly is not None
        assert sorted(plan.disassembly.assembly_order) == sorted(
            p.stem for p in (inputs / name).glob("*.stl")
        )
    assert "panel.stl" in by_name["bad"]["reason"]
    assert not (out / "bad" / "plan.json").exists()
    assert by_name["sealed"]["reason"]
    assert read_plan(out / "sealed" / "plan.json").status == "no-plan"

    # Resuming: nothing is planned again, and no record is rewritten.
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/result.json")}
    report = run_batch([inputs], out, LocalRunner(2), settings=NO_ARMS_60, console=_quiet())
    assert report.planned_now == () and len(report.skipped) == 5
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/result.json")} == stamps
    assert _statuses(out)["box"] == "planned"

    # A run with the arms stage is not the same work: a --no-arms record does not count.
    box = json.loads((out / "box" / "result.json").read_text())
    assert box["arms"] is False


def test_crash_and_timeout_do_not_stop_the_rest(
    inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    paths = [inputs / "box", inputs / "table", inputs / "shelf"]
    monkeypatch.setenv("FURNIPLAN_TEST_CRASH", "table")
    monkeypatch.setenv("FURNIPLAN_TEST_HANG", "box")
    report = run_batch(paths, out, LocalRunner(2), settings=NO_ARMS_8, console=_quiet())
    assert not report.interrupted
    by_name = {r.name: r for r in report.results}
    assert by_name["table"].status == "crashed"
    assert "SIGSEGV" in by_name["table"].reason
    assert by_name["box"].status == "timeout"
    assert "killed" in by_name["box"].reason
    assert by_name["shelf"].status == "planned"
    assert _statuses(out) == {"box": "timeout", "table": "crashed", "shelf": "planned"}

    # Rerun: failures are kept unless retried; with --retry-failed they are planned again.
    monkeypatch.delenv("FURNIPLAN_TEST_CRASH")
    monkeypatch.delenv("FURNIPLAN_TEST_HANG")
    again = run_batch(paths, out, LocalRunner(1), settings=NO_ARMS_8, console=_quiet())
    assert again.planned_now == ()
    retried = run_batch(
        paths, out, LocalRunner(2), settings=NO_ARMS_60, retry_failed=True, console=_quiet()
    )
    assert sorted(retried.planned_now) == ["box", "table"]
    assert set(_statuses(out).values()) == {"planned"}


@pytest.mark.slow
def test_ikea_and_asap_folders(shared_data: Path, tmp_path: Path) -> None:
    paths = [shared_data / "ikea-dev" / "chair_agne_0010", shared_data / "asap-beam"]
    out = tmp_path / "out"
    report = run_batch(paths, out, LocalRunner(2), settings=NO_ARMS_60, console=_quiet())
    by_name = {r.name: r for r in report.results}
    assert by_name["asap-beam"].units == "cm"  # an ASAP folder is read in centimetres
    assert by_name["asap-beam"].status == "planned" and by_name["asap-beam"].parts == 5
    assert by_name["chair_agne_0010"].status == "planned"
    assert by_name["chair_agne_0010"].parts == 4


def test_ray_local_cluster(inputs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ray = pytest.importorskip("ray")
    out = tmp_path / "out"
    paths = [inputs / n for n in ("bad", "box", "sealed", "shelf", "table")]
    monkeypatch.setenv("FURNIPLAN_TEST_CRASH", "table")  # its worker dies on every try
    monkeypatch.setenv("FURNIPLAN_TEST_CRASH_ONCE", "box")  # on the first only: retried
    monkeypatch.setenv("FURNIPLAN_TEST_HANG", "shelf")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        # Long enough for a loaded machine's worker to import furniplan and plan the box;
        # as modelled, so the sealed part's refusal does not wait on every resting pose.
        settings = BatchSettings(arms=False, timeout_s=45.0, options={"orientation": "as-is"})
        report = run_batch(paths, out, RayRunner(None), settings=settings, console=_quiet())
    finally:
        ray.shutdown()
    assert _statuses(out) == {
        "bad": "bad-input",
        "box": "planned",
        "sealed": "no-plan",
        "shelf": "timeout",
        "table": "crashed",
    }
    by_name = {r.name: r for r in report.results}
    assert "the worker died on each of 2 tries; last: WorkerCrashedError" in (
        by_name["table"].reason
    )
    assert str(inputs / "bad") in by_name["bad"].reason  # the driver's path, not the worker's copy
    assert by_name["box"].parts == PARTS["box"]
    plan = read_plan(out / "box" / "plan.json")
    assert plan.source == str((inputs / "box").resolve())
    assert plan.disassembly is not None
    assert len(plan.disassembly.removal_order) == PARTS["box"]


def test_a_sampling_budget_refusal_is_its_own_status_and_final(tmp_path: Path) -> None:
    """A search cut by its sampling budget is "budget", not "no-plan" (no proof) nor
    "timeout" (counted in checks, another run repeats it): resuming keeps it."""
    folder = tmp_path / "window"
    folder.mkdir()
    for part in block_behind_window().parts:
        part.mesh.copy().apply_transform(part.T_world_part).export(folder / f"{part.name}.stl")
    task = Task("window", folder, "m", arms=False, timeout_s=120.0,
                options=(("orientation", "as-is"),))  # fmt: skip
    output = run_task(task)
    assert output.result.status == "budget", output.result.reason
    assert "not proven impossible" in output.result.reason
    save(tmp_path / "out", output)
    assert is_done(tmp_path / "out", task, False) is not None
    assert is_done(tmp_path / "out", task, True) is not None


def test_the_terminal_summary_is_readable_at_80_columns(tmp_path):
    """Names whole and the key columns at 80 columns; every column in summary.csv."""
    from rich.console import Console

    from furniplan.batch import Result, print_summary, read_csv, write_csv

    why = "part 'door_left' is blocked along +z by 'top' and along -x by 'side_right'"
    results = [
        Result("cabinet_with_two_doors", "/d/a", "planned", "", 12, 1.2, 30.0, 45.3, 100,
               {"load": 1.0}, 300.0),
        Result("planner_hard_case_17", "/d/b", "no-plan", why, 7, 1.2, None, 3.3, 10),
    ]  # fmt: skip
    console = Console(width=80, record=True)
    print_summary(console, results, write_csv(tmp_path, results))
    text = console.export_text()
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "cabinet_with_two_doors" in text and "planner_hard_case_17" in text
    assert "…" not in text and "'side_right'" in text.replace("\n", " ")
    assert "summary.csv" in text.replace("\n", "")
    (row, _) = read_csv(tmp_path / "summary.csv")
    assert row["name"] == "cabinet_with_two_doors" and row["arm_s"] == "30.000"
    assert row["time_load_s"] == "1.000" and row["peak_rss_mb"] == "300.000"
