"""The public API (``furniplan.__all__``) and the runnable examples that use only it."""

from __future__ import annotations

import ast
import importlib
import os
import subprocess
import sys
from pathlib import Path

import furniplan

REPO = Path(__file__).resolve().parents[2]
INIT = REPO / "src" / "furniplan" / "__init__.py"
SCRIPTS = ("plan_a_model.py", "inspect_a_plan.py", "validate_a_plan.py")
# The subprocesses import the furniplan under test, from any working folder.
_SRC = str(Path(furniplan.__file__).resolve().parents[1])
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([_SRC, os.environ.get("PYTHONPATH", "")])}


def _type_checking_names() -> set[str]:
    tree = ast.parse(INIT.read_text(encoding="utf-8"))
    (block,) = [n for n in tree.body if isinstance(n, ast.If)]
    return {
        a.asname or a.name for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names
    }


def test_every_public_name_loads_from_the_module_it_is_typed_from():
    public = set(furniplan.__all__) - {"__version__"}
    assert public == _type_checking_names()
    tree = ast.parse(INIT.read_text(encoding="utf-8"))
    (block,) = [n for n in tree.body if isinstance(n, ast.If)]
    typed = {a.name: n.module for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names}
    for name in sorted(public):  # the very object of the module its annotation names
        assert getattr(furniplan, name) is getattr(importlib.import_module(typed[name]), name)
    assert public <= set(dir(furniplan))


def test_import_furniplan_loads_no_planner():
    code = (
        "import sys, furniplan; print(sorted(m for m in sys.modules if m.startswith('furniplan')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['furniplan', 'furniplan.lazy_names']"


def test_the_examples_use_only_the_public_api():
    for name in SCRIPTS:
        tree = ast.parse((REPO / "examples" / name).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("furniplan"), (name, node.module)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    assert a.name == "furniplan" or not a.name.startswith("furniplan."), name


def test_the_examples_plan_inspect_and_validate_the_box(tmp_path):
    """Run as a newcomer would, one after the other in a fresh folder."""
    env = {**ENV, "COLUMNS": "200"}

    def run(name: str, *args: str) -> str:
        r = subprocess.run(
            [sys.executable, str(REPO / "examples" / name), *args],
            cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env,
        )  # fmt: skip
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout

    planned = run("plan_a_model.py")
    assert "box: planned" in planned and "6 placements by two arms" in planned
    plan_json = tmp_path / "out" / "box" / "plan.json"
    assert plan_json.is_file() and (tmp_path / "out" / "box" / "plan.html").is_file()
    shown = run("inspect_a_plan.py")
    assert shown.count("  step ") == 6 and "arm A places bottom" in shown
    assert "MuJoCo validation: OK" in run("validate_a_plan.py", str(plan_json))
