"""The ``furniplan`` command as a user runs it: output, exit codes, no tracebacks."""

from __future__ import annotations

import json
import os
import pstats
import subprocess
import sys
from pathlib import Path

import pytest
from fixtures_geometry import block_behind_window, sealed_in_box

from furniplan.cli import ExitCode, main
from furniplan.phase_clock import OTHER, PHASES

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the real command in a subprocess, as a user would."""
    return subprocess.run(
        [sys.executable, "-m", "furniplan.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
        env={**os.environ, "COLUMNS": "200"},
    )


def test_help_and_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for command in ("inspect", "plan", "demo", "models"):
        assert command in out
    with pytest.raises(SystemExit):
        main(["--version"])
    assert "furniplan 0." in capsys.readouterr().out


def test_inspect_table_shows_parts_and_contacts() -> None:
    r = run_cli("inspect", str(EXAMPLES / "table"), "--units", "mm")
    assert r.returncode == ExitCode.OK, r.stderr
    for name in ("top", "trim_front", "leg_front_left"):
        assert name in r.stdout
    assert "connected: True" in r.stdout


def test_inspect_json_gives_what_inspect_prints() -> None:
    shown = run_cli("inspect", str(EXAMPLES / "table"), "--units", "mm")
    r = run_cli("inspect", str(EXAMPLES / "table"), "--units", "mm", "--json")
    assert r.returncode == ExitCode.OK, r.stderr
    report = json.loads(r.stdout)  # nothing but the JSON on stdout
    assert report["assembly"] == "table" and report["units"] == "mm"
    names = [p["name"] for p in report["parts"]]
    assert len(names) == len(set(names)) > 0 and all(n in shown.stdout for n in names)
    top = next(p for p in report["parts"] if p["name"] == "top")
    assert f"{top['volume_cm3']:.1f}" in shown.stdout and top["file"] == "top.stl"
    assert len(top["size_mm"]) == 3 and min(top["size_mm"]) == pytest.approx(top["thickness_mm"])
    assert f"contact graph: {len(report['contacts'])} contacts" in shown.stdout
    assert report["connected"] is True and "connected: True" in shown.stdout
    for c in report["contacts"]:
        assert c["a"] < c["b"] and c["gap_mm"] >= 0 and len(c["normal"]) == 3
    assert all(w in shown.stdout for w in report["warnings"])


def test_missing_path_is_a_clear_error_without_traceback(tmp_path: Path) -> None:
    missing = tmp_path / "no_such_folder"
    r = run_cli("inspect", str(missing))
    assert r.returncode == ExitCode.INPUT
    assert "no_such_folder" in r.stderr
    assert "Traceback" not in r.stderr + r.stdout


def test_folder_without_meshes_is_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("not a mesh")
    r = run_cli("plan", str(tmp_path), "--no-arms", "--out", str(tmp_path / "out"))
    assert r.returncode == ExitCode.INPUT
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists(), "a failed run must leave no output behind"


def test_models_make_and_bad_option(tmp_path: Path) -> None:
    r = run_cli("models", "make", "box", str(tmp_path / "box"))
    assert r.returncode == ExitCode.OK, r.stderr
    assert sorted(p.stem for p in (tmp_path / "box").glob("*.stl")) == sorted(
        ["bottom", "left", "front", "back", "right", "top"]
    )
    r = run_cli("models", "make", "box", str(tmp_path / "b2"), "colour=red")
    assert r.returncode == ExitCode.INPUT
    assert "colour" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("models", "make", "sofa", str(tmp_path / "b3"))
    assert r.returncode == ExitCode.INPUT and "table" in r.stderr


def test_plan_no_arms_writes_json(tmp_path: Path) -> None:
    r = run_cli("plan", str(EXAMPLES / "box"), "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["status"] == "planned"
    assert sorted(data["disassembly"]["removal_order"]) == sorted(
        ["bottom", "left", "front", "back", "right", "top"]
    )
    assert not list(tmp_path.glob(".*.part")), "no temporary files left behind"


def test_a_cup_size_out_of_range_is_a_clear_error(tmp_path: Path) -> None:
    r = run_cli("plan", str(EXAMPLES / "box"), "--cup", "0.03", "--out", str(tmp_path / "out"))
    assert r.returncode == ExitCode.INPUT
    assert "--cup: 0.03: the suction cup diameter is in millimetres, from 5 to 200" in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("make", "code", "words"),
    [
        # The block lies in the shell's closed cavity: proven, exit 2.
        (sealed_in_box, ExitCode.NO_PLAN, ("No Plan Possible", "closed cavity of shell")),
        # A way out exists, but RRT-Connect's budget of checks misses it: exit 3.
        (
            block_behind_window,
            ExitCode.TIMEOUT,
            ("not proven impossible", "block with shell present", "10000 validity checks"),
        ),
    ],
)
def test_no_plan_is_exit_2_only_when_proven(tmp_path: Path, make, code, words) -> None:
    for part in make().parts:
        mesh = part.mesh.copy().apply_transform(part.T_world_part)
        mesh.export(tmp_path / f"{part.name}.stl")
    r = run_cli("plan", str(tmp_path), "--units", "m", "--no-arms", "--orientation", "as-is",
                "--json")  # fmt: skip
    text = " ".join(r.stderr.split())
    assert r.returncode == code, r.stderr
    assert "Traceback" not in text and all(w in text for w in words), text
    # --json: the refusal for scripts too, with where the time went.
    data = json.loads(r.stdout)
    assert data["status"] == ("no-plan" if code == ExitCode.NO_PLAN else "budget")
    assert words[-1] in " ".join(data["reason"].split())
    assert data["phase_s"]["sequence"] > 0.0


def _split(data: dict) -> dict[str, float]:
    """The ``--json`` split, checked: every phase, "other" last, adding up to the wall time."""
    phases = data["phase_s"]
    assert list(phases) == [*PHASES, OTHER]
    assert all(s >= 0.0 for s in phases.values())
    assert sum(phases.values()) == pytest.approx(data["wall_s"], abs=0.02)
    return phases


def test_plan_json_says_where_the_time_went_and_profile_is_readable(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = run_cli("plan", str(EXAMPLES / "box"), "--units", "mm", "--json", "--profile",
                "--out", str(out))  # fmt: skip
    assert r.returncode == ExitCode.OK, r.stderr
    phases = _split(json.loads(r.stdout))
    for name in ("load", "contacts", "sequence", "grasps", "staging", "arms", "timing", "outputs"):
        assert phases[name] > 0.0, name
    assert phases["validation"] == 0.0
    functions = {f[2] for f in pstats.Stats(str(out / "plan.prof")).stats}  # type: ignore[attr-defined]
    assert {"plan_poses", "write_outputs"} <= functions

    # validate --json: the verdict and its own split (here cut short by its --timeout).
    r = run_cli("validate", str(out / "plan.json"), "--json", "--profile", "--timeout", "1")
    assert r.returncode == ExitCode.TIMEOUT, r.stderr
    data = json.loads(r.stdout)
    assert data["status"] == "timeout" and "1 s" in data["reason"]
    _split(data)
    assert (out / "validate.prof").is_file()
    assert "Traceback" not in r.stderr


def test_validate_json_of_a_plan_without_arms(tmp_path: Path) -> None:
    r = run_cli("plan", str(EXAMPLES / "box"), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    r = run_cli("validate", str(tmp_path / "plan.json"), "--json")
    assert r.returncode == ExitCode.INVALID, r.stderr
    data = json.loads(r.stdout)
    assert data["ok"] is False and data["samples"] == 0 and data["summary"]
    assert _split(data)["load"] > 0.0


def test_profile_needs_an_output_folder() -> None:
    r = run_cli("plan", str(EXAMPLES / "box"), "--profile")
    assert r.returncode == ExitCode.INPUT
    assert "--profile writes DIR/plan.prof" in r.stderr and "Traceback" not in r.stderr
