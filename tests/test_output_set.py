"""The files of one plan are one set: the same plan id in each, put in place together,
and never a file furniplan did not write replaced."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from furniplan import deadline
from furniplan.cli import ExitCode
from furniplan.io.plan_outputs import OUTPUT_NAMES, PNG_ID_KEY, write_outputs
from furniplan.pipeline import plan_path

REPO = Path(__file__).resolve().parents[1]
BOX = REPO / "examples" / "box"


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "furniplan.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)


def ids(folder: Path) -> dict[str, str | None]:
    """The plan id each output file in ``folder`` carries (None: the file is absent)."""
    out: dict[str, str | None] = dict.fromkeys(OUTPUT_NAMES)
    if (folder / "plan.json").exists():
        out["plan.json"] = json.loads((folder / "plan.json").read_text())["plan_id"]
    if (folder / "plan.html").exists():
        page = (folder / "plan.html").read_text()
        m = re.search(r'name="furniplan-plan-id" content="([0-9a-f]+)"', page)
        out["plan.html"] = m.group(1) if m else ""
    for name in ("exploded.png", "storyboard.png"):
        if (folder / name).exists():
            with Image.open(folder / name) as im:
                out[name] = im.info.get(PNG_ID_KEY, "")
    return out


@pytest.fixture(scope="module")
def box():
    return plan_path(BOX, units="mm", arms=False)


def test_every_file_carries_the_plan_id(tmp_path):
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    found = ids(tmp_path)
    assert len(set(found.values())) == 1 and re.fullmatch(r"[0-9a-f]{16}", found["plan.json"])
    assert found["plan.json"] in (tmp_path / "plan.html").read_text().split('plan-id">')[1]


def test_files_it_did_not_write_are_never_touched(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "plan.json").write_text('{"my": "own plan"}')
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.INPUT
    assert "plan.json, which furniplan did not write" in r.stderr and "Traceback" not in r.stderr
    assert (tmp_path / "plan.json").read_text() == '{"my": "own plan"}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "plan.json"]
    (tmp_path / "plan.json").unlink()
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(tmp_path))
    assert r.returncode == ExitCode.OK, r.stderr
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_figures_past_the_deadline_are_skipped_and_old_ones_removed(box, tmp_path):
    first = write_outputs(box.plan, box.assembly, tmp_path)
    assert len(first.paths) == 4
    other = plan_path(BOX, units="mm", arms=False, config=_paper())
    deadline.start(1e-9)
    try:
        written = write_outputs(other.plan, other.assembly, tmp_path)
    finally:
        deadline.stop()
    assert written.skipped == ("exploded.png", "storyboard.png")
    assert written.plan_id != first.plan_id
    found = ids(tmp_path)
    assert found == {"plan.json": written.plan_id, "plan.html": written.plan_id,
                     "exploded.png": None, "storyboard.png": None}  # fmt: skip


def _paper():
    from furniplan.config import PlanConfig

    return PlanConfig(strategy="paper")


def test_a_run_killed_while_writing_leaves_the_previous_set(tmp_path):
    out = tmp_path / "out"
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--out", str(out))
    assert r.returncode == ExitCode.OK, r.stderr
    before = ids(out)
    assert len(set(before.values())) == 1
    for delay in (0.0, 0.3):
        # Another plan of the same box (the paper's strategy: another id), killed while
        # its files are being written.
        proc = subprocess.Popen(
            [sys.executable, "-m", "furniplan.cli", "plan", str(BOX), "--units", "mm",
             "--no-arms", "--strategy", "paper", "--out", str(out)],
            cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            while proc.poll() is None and not list(out.glob(".*.part")):
                time.sleep(0.005)
            time.sleep(delay)
            assert proc.poll() is None, "the run finished before it could be killed"
            os.kill(proc.pid, signal.SIGKILL)
        finally:
            proc.wait()
        assert ids(out) == before, f"killed {delay} s into writing: the set is mixed"
    # The next run sweeps what the killed ones left and writes its whole set.
    r = run_cli("plan", str(BOX), "--units", "mm", "--no-arms", "--strategy", "paper",
                "--out", str(out))  # fmt: skip
    assert r.returncode == ExitCode.OK, r.stderr
    after = ids(out)
    assert len(set(after.values())) == 1 and after != before
    assert not list(out.glob(".*.part"))


def test_a_part_named_with_html_is_escaped_in_the_page(tmp_path):
    """The page's markup never holds the name raw (the browser check is in test_browser.py)."""
    from conftest import write_stl_folder

    from furniplan.io.plan_json import plan_id
    from furniplan.output.html import replay_html

    name = "<img src=x onerror=alert(1)>"
    folder = write_stl_folder(
        tmp_path / "bp",
        {"base": ((200, 200, 20), (0, 0, 10)), name: ((100, 100, 50), (0, 0, 45))},
    )
    planned = plan_path(folder, units="mm", arms=False)
    page = replay_html(
        planned.plan, planned.assembly, plan_id=plan_id(planned.plan, planned.assembly)
    )
    head, rest = page.split('id="furniplan-data">')
    data, tail = rest.split("</script>", 1)
    assert "<img" not in head + tail  # in the markup only escaped; in the data, JSON text
    assert "</" not in data
    assert name in {s["part"] for s in json.loads(data.replace("<\\/", "</"))["steps"]}
