"""Tests use furniplan by its packages' names (``from furniplan.grasps import
Friction``), not by the modules inside a package; every name a package offers
loads, and importing a package loads none of its modules.

A function named like its module (``from furniplan.cell.work_reach import
work_reach``) is the one exception: the package's attribute of that name is the
module, once imported."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
SRC = TESTS.parent / "src" / "furniplan"
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/__init__.py"))


def deep_imports(source: str) -> list[tuple[int, str]]:
    """(line, ``module.name``) of each import of a name from a module inside a
    furniplan package, but a function named like its module."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] == "furniplan" and len(parts) > 2:
                found += [(node.lineno, f"{node.module}.{a.name}")
                          for a in node.names if a.name != parts[-1]]  # fmt: skip
    return found


def test_tests_import_from_packages():
    found = [
        f"{path.relative_to(TESTS)}:{line} {name}"
        for path in sorted(TESTS.rglob("*.py"))
        for line, name in deep_imports(path.read_text(encoding="utf-8"))
    ]
    assert not found, "import these from their package:\n" + "\n".join(found)


def test_the_rule_sees_a_deep_import():
    src = "from furniplan.grasps.jaws.pads import MIN_OVERLAP_M\nfrom furniplan.grasps import X\n"
    assert deep_imports(src) == [(1, "furniplan.grasps.jaws.pads.MIN_OVERLAP_M")]
    assert deep_imports("from furniplan.cell.work_reach import work_reach\n") == []


@pytest.mark.parametrize("package", PACKAGES)
def test_every_name_a_package_offers_loads(package):
    mod = importlib.import_module(f"furniplan.{package}")
    missing = [name for name in getattr(mod, "__all__", ()) if not hasattr(mod, name)]
    assert not missing, f"furniplan.{package} offers names it cannot load: {missing}"


def test_importing_a_package_loads_none_of_its_modules():
    code = (
        "import sys, furniplan.geometry, furniplan.grasps, furniplan.two_arm;"
        "print(sorted(m for m in sys.modules if m.startswith('furniplan.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert set(eval(out.stdout)) == {  # noqa: S307 - our own printout
        "furniplan.geometry", "furniplan.grasps", "furniplan.two_arm", "furniplan.lazy_names",
    }  # fmt: skip
