"""--timeout holds for the whole command on a hard case: it answers soon after the
deadline, names the phase it was in, and a plan it found is still written.

The bounds here (15 s for --timeout 5) are what a kept deadline implies on a loaded
machine, not speed figures; the exact overrun is measured in bench/.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_output import hand_arm_plan
from test_plan_files import _run

from furniplan.cli import ExitCode
from furniplan.io import write_plan
from furniplan.models import write_model
from furniplan.pipeline import sequence_path

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
ANSWER_WITHIN_S = 15.0


@pytest.fixture(scope="module")
def hard(tmp_path_factory) -> Path:
    """92 thin panels: a bookshelf of 8 columns and 80 shelves, 6 mm thick."""
    folder = tmp_path_factory.mktemp("hard") / "shelf"
    write_model("bookshelf", folder, columns=8, shelves=80, thickness=6.0, back=1,
                width=800.0, height=800.0)  # fmt: skip
    return folder


def timed(*args: str) -> tuple[subprocess.CompletedProcess[str], float]:
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "furniplan.cli", *args],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )  # fmt: skip
    return r, time.monotonic() - t0


def test_two_arm_planning_of_a_hard_case_answers_by_the_deadline(hard, tmp_path):
    out = tmp_path / "out"
    r, took = timed("plan", str(hard), "--units", "mm", "--timeout", "5", "--out", str(out))
    assert took < ANSWER_WITHIN_S, f"answered after {took:.1f} s under --timeout 5"
    assert r.returncode == ExitCode.TIMEOUT, r.stderr
    assert "no plan found in 5 s (time ran out while " in r.stderr
    assert "not proven impossible" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_a_sequence_found_is_written_even_if_the_figures_run_out_of_time(hard, tmp_path):
    out = tmp_path / "out"
    r, took = timed("plan", str(hard), "--units", "mm", "--no-arms", "--timeout", "5",
                    "--out", str(out))  # fmt: skip
    assert took < ANSWER_WITHIN_S
    assert r.returncode in (ExitCode.OK, ExitCode.TIMEOUT), r.stderr
    if r.returncode == ExitCode.OK:  # the figures may be skipped, never the plan
        assert json.loads((out / "plan.json").read_text())["status"] == "planned"
        assert (out / "plan.html").is_file()
        drawn = (out / "exploded.png").exists() and (out / "storyboard.png").exists()
        assert drawn or "not drawn" in r.stderr
    else:
        assert "time ran out while" in r.stderr and not out.exists()


def test_batch_tasks_stop_at_their_own_deadline(hard, tmp_path):
    out = tmp_path / "batch"
    r, took = timed("batch", str(hard), "--out", str(out), "--units", "mm", "--timeout", "3")
    assert r.returncode == ExitCode.OK, r.stderr
    result = json.loads(next(out.glob("*/result.json")).read_text())
    assert result["status"] == "timeout"
    # The planner's own answer, not the runner killing it a grace period later.
    assert "time ran out while" in result["reason"]
    assert result["peak_rss_mb"] > 0
    assert "peak_rss_mb" in (out / "summary.csv").read_text().splitlines()[0]


def test_validate_answers_by_its_timeout(tmp_path, capsys):
    box = sequence_path(EXAMPLES / "box", units="mm")
    plan = write_plan(hand_arm_plan(box.assembly, box.plan.disassembly), tmp_path / "plan.json",
                      box.assembly)  # fmt: skip
    assert _run(["validate", str(plan), "--timeout", "0.01"]) == ExitCode.TIMEOUT
    err = capsys.readouterr().err
    assert "not validated: the plan was not checked to the end in 0.01 s" in err
    # Where it runs out depends on how fast the plan loads (the assembly may be cached).
    assert "(time ran out while " in err
