"""The bad-input corpus (tests/make_bad_inputs.py) through the real command, in a subprocess.

Each case: the exit code, the message naming the file or part and what to do,
no traceback, and no plan file left in ``--out`` when the input is refused.
Loader cases already covered in-process by test_bad_input.py are not repeated
there; here the whole command is judged.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from make_bad_inputs import BACK, BASE, CASES, binary_stl, box, write_case

from furniplan.blueprint import load_assembly
from furniplan.cli import ExitCode

REPO = Path(__file__).resolve().parents[2]
MAX_RSS_MB = 4096.0  # the 1,000,000-triangle case must stay well inside a laptop's memory

# case -> (exit code, words the output must hold)
EXPECTED: dict[str, tuple[int, tuple[str, ...]]] = {
    "empty_folder": (ExitCode.INPUT, ("empty_folder", "no mesh files", "nothing", ".stl")),
    "non_mesh_files": (
        ExitCode.INPUT,
        ("no mesh files", "drawing.pdf", "photo.jpg", "readme.txt", "Readable extensions"),
    ),
    "truncated_binary_stl": (
        ExitCode.INPUT,
        ("back.stl", "truncated", "12 triangles", "684 bytes", "654 bytes", "Re-export"),
    ),
    "ascii_syntax_error": (
        ExitCode.INPUT,
        ("back.stl", "syntax error on line 10", "expected 'outer loop'", "outer lop"),
    ),
    "nan_coordinates": (ExitCode.INPUT, ("'back'", "back.stl", "NaN or infinite", "re-export")),
    "zero_area_faces": (ExitCode.OK, ("warning", "'back'", "removed 3 degenerate (zero-area)")),
    "single_triangle": (
        ExitCode.INPUT,
        ("'flap'", "flap.stl", "encloses no volume", "1 triangles", "closed solid"),
    ),
    "inverted_normals": (ExitCode.OK, ("warning", "'back'", "inside out", "turned outside out")),
    "thousand_times_too_large": (ExitCode.OK, ("warning", "400 m across", "--units")),
    "same_part_twice": (
        ExitCode.INPUT,
        ("'back'", "'back_copy'", "back_copy.stl", "exported twice", "Remove one"),
    ),
    "part_inside_another": (
        ExitCode.INPUT,
        ("'dowel'", "dowel.stl", "entirely inside part 'base'", "model the hole"),
    ),
    "two_separate_pieces": (
        ExitCode.NO_PLAN,
        ("falls apart into 2 groups", "not one connected piece", "far_back", "far_base"),
    ),
}
SLOW = {"million_triangles"}


def run_cli(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "furniplan.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
        env={**os.environ, "COLUMNS": "250"},
    )


def assert_clean(result: subprocess.CompletedProcess[str], code: int, words) -> str:
    out = " ".join((result.stdout + result.stderr).split())
    assert "Traceback" not in out, out
    assert result.returncode == code, out
    for word in words:
        assert word in out, f"{word!r} not in {out!r}"
    return out


def test_every_case_has_an_expectation():
    assert set(CASES) == set(EXPECTED) | SLOW


@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_case_through_the_cli(tmp_path, case):
    blueprint = write_case(case, tmp_path / "corpus")
    out_dir = tmp_path / "out"
    code, words = EXPECTED[case]
    result = run_cli("plan", str(blueprint), "--units", "mm", "--no-arms", "--out", str(out_dir))
    out = assert_clean(result, code, words)
    written = sorted(p.name for p in out_dir.iterdir()) if out_dir.exists() else []
    if code == ExitCode.OK:
        assert "plan.json" in written, out
        plan = json.loads((out_dir / "plan.json").read_text())
        assert plan["status"] == "planned"
    else:
        assert written == [], f"left behind after a refusal: {written}"


def test_inspect_reports_refusals_too(tmp_path):
    result = run_cli("inspect", str(write_case("same_part_twice", tmp_path)), "--units", "mm")
    assert_clean(result, ExitCode.INPUT, ("exported twice",))


def test_too_large_guessed_units_still_warn(tmp_path):
    result = run_cli("inspect", str(write_case("thousand_times_too_large", tmp_path)))
    assert_clean(result, ExitCode.OK, ("guessed 'mm'", "400 m across", "--units"))


def test_repaired_cases_give_the_right_solid(tmp_path):
    for case in ("zero_area_faces", "inverted_normals"):
        assembly = load_assembly(write_case(case, tmp_path), units="mm")
        back = assembly.part("back")
        assert back.volume_m3 == pytest.approx(0.4 * 0.02 * 0.2, rel=1e-6)
        assert back.watertight and back.volume_method == "mesh"


def test_dowel_between_two_panels_is_not_refused(tmp_path):
    # A dowel half in the base, half in the back: real furniture, not "inside another".
    folder = tmp_path / "dowelled"
    folder.mkdir()
    binary_stl(folder / "base.stl", box(*BASE).triangles)
    binary_stl(folder / "back.stl", box(*BACK).triangles)
    binary_stl(folder / "dowel.stl", box((8.0, 8.0, 30.0), (0.0, 140.0, 20.0)).triangles)
    assembly = load_assembly(folder, units="mm")
    assert assembly.names == ("back", "base", "dowel")


def test_a_flush_part_within_bounds_is_not_inside(tmp_path):
    # A block on the base whose bounds sit within the base's in x and y, not in z.
    folder = tmp_path / "flush"
    folder.mkdir()
    binary_stl(folder / "base.stl", box(*BASE).triangles)
    binary_stl(folder / "block.stl", box((50.0, 50.0, 20.0), (0.0, 0.0, 30.0)).triangles)
    assert load_assembly(folder, units="mm").names == ("base", "block")


RSS_WRAPPER = (
    # The command in-process, then its peak memory on stderr.
    "import resource, sys\n"
    "from furniplan.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0\n"
    "print(f'PEAK_RSS_MB {rss:.0f}', file=sys.stderr)\n"
    "sys.exit(code)\n"
)


@pytest.mark.slow
def test_million_triangle_part_finishes_within_bounded_memory(tmp_path):
    blueprint = write_case("million_triangles", tmp_path / "corpus")
    out_dir = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-c", RSS_WRAPPER, "plan", str(blueprint), "--units", "mm"]
        + ["--no-arms", "--out", str(out_dir)],
        capture_output=True,
        text=True,
        timeout=600,  # a hard bound, not a timing assertion
        cwd=REPO,
        env={**os.environ, "COLUMNS": "250"},
    )
    assert_clean(result, ExitCode.OK, ("wrote",))
    rss = float(result.stderr.split("PEAK_RSS_MB")[-1].split()[0])
    assert rss < MAX_RSS_MB, f"peak RSS {rss:.0f} MB"
    plan = json.loads((out_dir / "plan.json").read_text())
    assert plan["status"] == "planned"
    triangles = load_assembly(blueprint, units="mm").part("back").mesh.faces
    assert len(triangles) == pytest.approx(1_000_000, rel=0.01)
    assert np.isfinite(rss)
