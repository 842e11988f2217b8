"""A plan names its blueprint relative to the plan file (2.3), its absolute path beside
it: ``cd out/table && furniplan export plan.json`` finds the meshes, and so do
``check`` and ``validate`` run from anywhere. Older plans, whose paths are relative
to the folder they were made in, read as before."""

from __future__ import annotations

import json
import lzma
import os
from pathlib import Path

import pytest
from conftest import run_command

from furniplan.cli import ExitCode
from furniplan.io import (
    load_plan_and_assembly,
    plan_id,
    plan_to_dict,
    read_plan,
    with_usable_locations,
    write_plan,
)
from furniplan.plan import PLAN_FORMAT_VERSION

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "examples" / "box"
OLD = ROOT / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"


@pytest.fixture
def made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The shipped box plan, read where it was made (the repository) and written again,
    as 2.3, into ``made/plan.json``."""
    monkeypatch.chdir(ROOT)
    old = tmp_path / "old.json"
    old.write_bytes(lzma.decompress(OLD.read_bytes()))
    plan, assembly = load_plan_and_assembly(old)
    assert plan.source == "examples/box"  # a 2.0 plan: relative to where it was made
    (tmp_path / "made").mkdir()
    return write_plan(plan, tmp_path / "made" / "plan.json", assembly)


def test_the_paths_are_stored_relative_to_the_plan_file(made):
    raw = json.loads(made.read_text())
    assert raw["format_version"] == PLAN_FORMAT_VERSION
    assert raw["source"] == Path(os.path.relpath(BOX, made.parent)).as_posix()
    assert raw["source_abs"] == str(BOX)
    for part in raw["parts"]:
        assert Path(part["source_abs"]).parent == BOX
        assert (made.parent / part["source"]).resolve() == Path(part["source_abs"])


def test_the_plan_is_used_from_its_own_folder_and_from_elsewhere(made, monkeypatch, capsys):
    monkeypatch.chdir(made.parent)  # cd out/table && furniplan export plan.json
    assert run_command(["export", "plan.json", "--format", "mjcf", "--out", "cell"]) == 0
    assert (made.parent / "cell").is_dir()
    assert run_command(["check", "plan.json"]) == ExitCode.OK
    elsewhere = made.parent.parent / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert run_command(["validate", str(made)]) == ExitCode.OK
    assert "OK" in capsys.readouterr().out


def test_a_moved_plan_falls_back_to_the_absolute_path(made, tmp_path):
    moved = tmp_path / "deeper" / "still" / "plan.json"
    moved.parent.mkdir(parents=True)
    made.rename(moved)
    plan = read_plan(moved)
    assert plan.source == str(BOX)
    gone = {"format_version": "2.3", "source": "../nowhere", "source_abs": "/nowhere/box"}
    assert with_usable_locations(gone, moved)["source"] == "/nowhere/box"  # named in errors


def test_an_old_plan_keeps_its_paths_relative_to_the_working_folder(tmp_path):
    old = {"format_version": "2.2", "source": "examples/box", "parts": [{"source": "a.stl"}]}
    assert with_usable_locations(old, tmp_path / "plan.json") == old


def test_the_plan_id_does_not_depend_on_where_the_plan_is_written(made, tmp_path):
    plan, assembly = load_plan_and_assembly(made)
    here = plan_to_dict(plan, assembly, made)
    there = plan_to_dict(plan, assembly, tmp_path / "a" / "b" / "plan.json")
    assert here["source"] != there["source"]
    assert here["plan_id"] == there["plan_id"] == plan_id(plan, assembly)
    assert here["plan_id"] == json.loads(made.read_text())["plan_id"]
