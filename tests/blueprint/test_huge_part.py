"""A 2-million-triangle part is refused early, with the numbers and what to do.

Measured (`plan --no-arms`, a 400 x 20 x 200 mm panel tessellated finely, beside a
12-triangle base): 1,000,000 triangles peaked at 2.5 GB, 2,000,000 at 4.7 GB, above
the 4 GB the issue allows; so furniplan refuses an assembly above
``MAX_TRIANGLES`` (1,500,000) from the STL headers, before reading a mesh, naming
the part, its triangle count and a decimation target. The 1,000,000-triangle case
still plans (tests/blueprint/test_bad_input_corpus.py).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh
from make_bad_inputs import BACK, _dense_grid_box, _good_parts, binary_stl
from test_bad_input_corpus import RSS_WRAPPER

from furniplan.blueprint import load_assembly
from furniplan.blueprint import validate as checks
from furniplan.cli import ExitCode
from furniplan.errors import BlueprintError

REPO = Path(__file__).resolve().parents[2]
MAX_RSS_MB = 4096.0
TWO_MILLION = 2_000_000


@pytest.fixture(scope="module")
def huge(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("huge") / "two_million"
    folder.mkdir()
    _good_parts(folder)  # the base and an ordinary back, then the back made dense
    binary_stl(folder / "back.stl", _dense_grid_box(*BACK, triangles=TWO_MILLION))
    return folder


def _plan(folder: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], float]:
    r = subprocess.run(
        [sys.executable, "-c", RSS_WRAPPER, "plan", str(folder), "--units", "mm", "--json", *extra],
        capture_output=True, text=True, timeout=600, cwd=REPO,
        env={**os.environ, "COLUMNS": "400"},
    )  # fmt: skip
    return r, float(r.stderr.split("PEAK_RSS_MB")[-1].split()[0])


@pytest.mark.parametrize("arms", [False, True], ids=["no-arms", "arms"])
def test_a_two_million_triangle_part_is_refused_with_the_numbers(huge, arms):
    r, rss = _plan(huge, *(() if arms else ("--no-arms",)))
    assert r.returncode == ExitCode.INPUT, r.stderr
    err = " ".join(r.stderr.split())
    assert "Traceback" not in err and json.loads(r.stdout)["status"] == "bad-input"
    assert "part 'back'" in err and "back.stl" in err
    triangles = int(err.split("has ")[1].split(" triangles")[0].replace(",", ""))
    assert triangles == pytest.approx(TWO_MILLION, rel=0.01)
    assert f"above the {checks.MAX_TRIANGLES:,}" in err and "Decimate 'back' to at most" in err
    assert rss < MAX_RSS_MB  # refused from the header: the mesh was never read


def test_the_limit_holds_for_every_format(tmp_path, monkeypatch):
    """OBJ has no header count: the limit is checked on the meshes as read."""
    folder = tmp_path / "obj"
    folder.mkdir()
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=50.0)  # 1,280 triangles
    sphere.export(folder / "ball.obj")
    trimesh.creation.box(extents=(200.0, 200.0, 20.0)).apply_translation((0.0, 0.0, -60.0)).export(
        folder / "base.obj"
    )
    monkeypatch.setattr(checks, "MAX_TRIANGLES", 1000)
    with pytest.raises(BlueprintError, match=r"part 'ball' .* has 1,280 triangles"):
        load_assembly(folder, units="mm")
    monkeypatch.setattr(checks, "MAX_TRIANGLES", 2000)
    assert load_assembly(folder, units="mm").names == ("ball", "base")


def test_under_the_limit_nothing_is_refused():
    checks.check_triangle_count([("a", Path("a.stl"), checks.MAX_TRIANGLES)])


def test_the_advice_targets_the_largest_part():
    with pytest.raises(BlueprintError) as e:
        checks.check_triangle_count(
            [("a", Path("a.stl"), 1_000_000), ("b", Path("b.stl"), 900_000)], limit=1_500_000
        )
    text = str(e.value)
    assert (
        "part 'a' (a.stl) has 1,000,000 triangles, 'b' 900,000: 1,900,000 in the assembly" in text
    )
    assert "Decimate 'a' to at most 600,000 triangles" in text
