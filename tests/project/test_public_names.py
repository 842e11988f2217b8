"""Tests use furniplan through its public names: no test imports a name (or a module)
starting with ``_`` from furniplan, nor reads such an attribute of what it imported
from furniplan (``furniplan._API``, ``antipodal._INTRINSIC``), so every helper a test
relies on is named, and documented, as part of the code's surface.

Every ``tests/**/*.py`` is parsed with ``ast`` (nothing is imported); dunder names
(``__version__``, ``__main__``) are public by Python's convention.
"""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_imports(source: str) -> list[tuple[int, str]]:
    """(line, dotted name) of each private furniplan name or module ``source`` imports."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "furniplan" and any(map(_private, parts)):
                    found.append((node.lineno, alias.name))
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] != "furniplan":
                continue
            for alias in node.names:
                if any(map(_private, [*parts, alias.name])):
                    found.append((node.lineno, f"{node.module}.{alias.name}"))
    return found


def _bound(tree: ast.AST) -> set[str]:
    """The names ``tree`` binds by importing from furniplan."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.asname or a.name.split(".")[0] for a in node.names
                      if a.name.split(".")[0] == "furniplan"}  # fmt: skip
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("furniplan"):
            names |= {a.asname or a.name for a in node.names if node.level == 0}
    return names


def private_attributes(source: str) -> list[tuple[int, str]]:
    """(line, expression) of each private attribute read of a name imported from furniplan."""
    tree = ast.parse(source)
    bound = _bound(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            root = node.value
            while isinstance(root, ast.Attribute):
                root = root.value
            if isinstance(root, ast.Name) and root.id in bound:
                found.append((node.lineno, ast.unparse(node)))
    return found


def test_no_test_imports_a_private_furniplan_name() -> None:
    offenders = [
        f"{path.relative_to(TESTS)}:{line} {name}"
        for path in sorted(TESTS.rglob("*.py"))
        for line, name in private_imports(path.read_text(encoding="utf-8"))
    ]
    assert not offenders, "\n".join(offenders)


def test_no_test_reads_a_private_attribute_of_furniplan() -> None:
    offenders = [
        f"{path.relative_to(TESTS)}:{line} {expr}"
        for path in sorted(TESTS.rglob("*.py"))
        for line, expr in private_attributes(path.read_text(encoding="utf-8"))
    ]
    assert not offenders, "\n".join(offenders)


def test_the_check_sees_every_kind_of_private_import() -> None:
    source = (
        "from furniplan.sim.replay import Advance, _hidden\n"
        "import furniplan._secret.module\n"
        "from furniplan.x._inner import shown\n"
        "from furniplan import __version__\n"
        "from helpers import _local\n"
        "import os\n"
        "def f():\n"
        "    from furniplan.cli.batch import _late\n"
    )
    assert sorted(private_imports(source)) == [
        (1, "furniplan.sim.replay._hidden"),
        (2, "furniplan._secret.module"),
        (3, "furniplan.x._inner.shown"),
        (8, "furniplan.cli.batch._late"),
    ]


def test_the_check_sees_a_private_attribute_of_furniplan() -> None:
    source = (
        "import os\n"
        "import furniplan\n"
        "import furniplan.grasps.jaws.antipodal as antipodal\n"
        "from furniplan.sim import replay\n"
        "os._exit(0)\n"
        "furniplan._API\n"
        "antipodal._INTRINSIC.clear()\n"
        "replay.Advance._step\n"
        "replay.__name__\n"
    )
    assert sorted(private_attributes(source)) == [
        (6, "furniplan._API"),
        (7, "antipodal._INTRINSIC"),
        (8, "replay.Advance._step"),
    ]
