"""A loaded machine gives the same answer: the box planned with both arms on a core
shared with busy loops (``taskset -c 0``) gives the plan.json of an unloaded run,
all but the measured times in ``stats``, and the same plan id (which leaves those
times out). Sampling budgets count checks, never seconds, so only speed differs."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_determinism import _without_measured_times

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "examples" / "box"
BUSY_LOOPS = 3

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("taskset") is None, reason="needs taskset (util-linux)"),
]


def _plan(out: Path, pin: tuple[str, ...] = ()) -> dict:
    r = subprocess.run(
        [*pin, sys.executable, "-m", "furniplan.cli", "plan", str(BOX), "--units", "mm",
         "--seed", "5", "--timeout", "1800", "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=2400, cwd=REPO,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return json.loads((out / "plan.json").read_text())


def test_a_plan_made_on_a_loaded_core_is_the_same(tmp_path):
    pin = ("taskset", "-c", "0")
    if subprocess.run([*pin, "true"], capture_output=True).returncode != 0:
        pytest.skip("taskset cannot pin to core 0 here")
    idle = _plan(tmp_path / "idle")
    busy = [
        subprocess.Popen([*pin, sys.executable, "-c", "while True: pass"])
        for _ in range(BUSY_LOOPS)
    ]
    try:
        loaded = _plan(tmp_path / "loaded", pin)
    finally:
        for p in busy:
            p.kill()
        for p in busy:
            p.wait()
    assert idle["steps"], "both arms planned"
    assert _without_measured_times(idle) == _without_measured_times(loaded)
    assert idle["plan_id"] == loaded["plan_id"]
