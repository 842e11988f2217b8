"""The same input and seed give the same plan.json in any process: nothing depends on
hash order (PYTHONHASHSEED), the load or the machine's speed, except measured times."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "examples" / "box"


def _plan(out: Path, hash_seed: str) -> dict:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    r = subprocess.run(
        [sys.executable, "-m", "furniplan.cli", "plan", str(BOX), "--units", "mm",
         "--seed", "3", "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=900, cwd=REPO, env=env,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return json.loads((out / "plan.json").read_text())


def _without_measured_times(plan: dict) -> dict:
    plan = dict(plan)
    plan["stats"] = {k: v for k, v in plan["stats"].items() if not k.endswith("_s")}
    plan["disassembly"] = dict(plan["disassembly"], stats=dict(plan["disassembly"]["stats"]))
    del plan["disassembly"]["stats"]["time_s"]
    return plan


@pytest.mark.slow
def test_two_arm_plan_is_the_same_across_processes(tmp_path):
    a = _plan(tmp_path / "a", "1")
    b = _plan(tmp_path / "b", "4242")
    assert a["steps"], "both arms planned"
    assert _without_measured_times(a) == _without_measured_times(b)
    assert a["plan_id"] == b["plan_id"]
