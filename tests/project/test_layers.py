"""Imports run one way: no cycle between furniplan's modules, nor between its top-level
packages (``output`` → ``io`` → ``output`` would be one).

Every module under ``src/furniplan`` is parsed with ``ast`` (nothing is imported), and
every ``import`` of a ``furniplan`` module is an edge: absolute or relative, at module
level or inside a function. ``from furniplan.x import y`` points at ``furniplan.x.y``
when that is a module, else at ``furniplan.x``. Imports under ``if TYPE_CHECKING:``
(annotations only) are edges of their own kind, counted between packages and in the
strict module check. A package's ``__main__`` is a program (``python -m``) that
nothing imports: between packages it stands on its own, above the package it is in.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import networkx as nx

SRC = Path(__file__).resolve().parents[2] / "src"


@dataclass(frozen=True)
class Edge:
    """``source`` imports ``target`` at ``line``; ``typing``: only under TYPE_CHECKING."""

    source: str
    target: str
    line: int
    typing: bool


def modules(src: Path, package: str = "furniplan") -> dict[str, tuple[Path, bool]]:
    """Module name → (file, is a package's ``__init__``), for every module of ``package``."""
    out = {}
    for path in sorted((src / package).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return out


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> list[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Every import statement under ``tree`` (functions included), and whether it is
    under ``if TYPE_CHECKING:``."""
    found: list[tuple[ast.Import | ast.ImportFrom, bool]] = []
    todo: list[tuple[ast.AST, bool]] = [(tree, False)]
    while todo:
        node, typing = todo.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append((node, typing))
        if isinstance(node, ast.If) and _type_checking(node.test):
            todo.extend((n, True) for n in node.body)
            todo.extend((n, typing) for n in node.orelse)
            continue
        todo.extend((n, typing) for n in ast.iter_child_nodes(node))
    return found


def import_edges(src: Path, package: str = "furniplan") -> tuple[list[Edge], list[str]]:
    """The edges between the modules of ``package``, and the imports that name none
    of them (``file:line name``)."""
    mods = modules(src, package)

    def nearest(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    edges: list[Edge] = []
    unresolved: list[str] = []
    for name, (path, is_package) in mods.items():
        here = name if is_package else name.rpartition(".")[0]
        for node, typing in _imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                wanted = [(a.name, a.name) for a in node.names]
            else:
                if node.level:
                    base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                    origin = ".".join(base + ([node.module] if node.module else []))
                else:
                    origin = node.module or ""
                wanted = [(f"{origin}.{a.name}", origin) for a in node.names]
            for full, origin in wanted:
                if full.split(".")[0] != package:
                    continue
                target = full if full in mods else nearest(origin)
                if target is None or (target != origin and full not in mods):
                    unresolved.append(f"{path.relative_to(src)}:{node.lineno} {full}")
                    continue
                if target != name:
                    edges.append(Edge(name, target, node.lineno, typing))
    return edges, unresolved


def unit(module: str) -> str:
    """The top-level package (or module) ``module`` belongs to; a ``__main__`` is its own."""
    parts = module.split(".")
    if parts[-1] == "__main__":
        return module
    return ".".join(parts[:2])


def cycles(edges: list[Edge], key=lambda m: m) -> list[str]:
    """One cycle of each strongly connected group of ``edges`` (nodes mapped by ``key``),
    as ``a -> b -> a`` with where each step is imported."""
    graph = nx.DiGraph()
    for e in edges:
        a, b = key(e.source), key(e.target)
        if a != b:
            graph.add_edge(a, b)
            graph.edges[a, b].setdefault("at", []).append(e)
    found = []
    for group in nx.strongly_connected_components(graph):
        if len(group) < 2:
            continue
        loop = nx.find_cycle(graph.subgraph(group))
        steps = []
        for a, b in loop:
            where = dict.fromkeys(f"{e.source}:{e.line}" for e in graph.edges[a, b]["at"])
            steps.append(f"{a} -> {b} ({', '.join(list(where)[:3])})")
        found.append(
            " -> ".join([loop[0][0], *(b for _, b in loop)]) + "\n    " + "\n    ".join(steps)
        )
    return sorted(found)


EDGES, UNRESOLVED = import_edges(SRC)


def test_every_furniplan_import_names_a_module():
    assert not UNRESOLVED, "imports of no furniplan module:\n" + "\n".join(UNRESOLVED)


def test_no_import_cycle_between_modules():
    found = cycles([e for e in EDGES if not e.typing])
    assert not found, "import cycles between modules:\n" + "\n".join(found)


def test_no_import_cycle_between_modules_counting_annotations():
    found = cycles(EDGES)
    assert not found, "import cycles between modules:\n" + "\n".join(found)


def test_no_import_cycle_between_top_level_packages():
    found = cycles(EDGES, key=unit)
    assert not found, "import cycles between top-level packages:\n" + "\n".join(found)


LAYERS = (
    "cli", "furniplan", "batch", "warm", "pipeline", "plan_options", "check", "io", "output",
    "sim", "cell", "two_arm", "staging", "plan_timeline", "plan", "grasps", "robot",
    "sequence", "motion", "blueprint", "models", "statics", "geometry", "deadline",
    "phase_clock", "config", "errors", "memory", "lazy_names", "disk_cache",
)  # fmt: skip
"""The top-level packages and modules from the top down (docs/architecture.md): each imports
only those after it. ``furniplan`` is the package's ``__init__``, the public API."""


def test_imports_run_down_the_layers():
    rank = {
        name if name == "furniplan" else f"furniplan.{name}": i for i, name in enumerate(LAYERS)
    }
    units = {unit(m) for m in modules(SRC) if not m.endswith("__main__")}
    assert units <= set(rank), f"not in LAYERS: {sorted(units - set(rank))}"
    upward = sorted(
        f"{e.source}:{e.line} imports {e.target}"
        for e in EDGES
        if not e.source.endswith("__main__")
        and unit(e.source) != unit(e.target)
        and rank[unit(e.source)] > rank[unit(e.target)]
    )
    assert not upward, "imports up the layers:\n" + "\n".join(upward)


def test_the_walk_sees_every_kind_of_import(tmp_path):
    """Relative, absolute, in a function, under TYPE_CHECKING; and a cycle is printed."""
    pkg = tmp_path / "furniplan"
    (pkg / "a").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a/__init__.py": "from .x import f\n",
        "a/x.py": "def f():\n    from furniplan.b import g\n",
        "a/y.py": "from . import x\nfrom ..b import g\nimport furniplan.a.x as ax\n",
        "b.py": (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from furniplan.a.y import T\n"
            "from furniplan.gone import h\n"
        ),
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    edges, unresolved = import_edges(tmp_path)
    got = {(e.source, e.target, e.typing) for e in edges}
    assert got == {
        ("furniplan.a", "furniplan.a.x", False),
        ("furniplan.a.x", "furniplan.b", False),
        ("furniplan.a.y", "furniplan.a.x", False),
        ("furniplan.a.y", "furniplan.b", False),
        ("furniplan.b", "furniplan.a.y", True),
    }
    assert unresolved == ["furniplan/b.py:4 furniplan.gone.h"]
    assert not cycles([e for e in edges if not e.typing])
    (found,) = cycles(edges)
    assert "furniplan.b -> furniplan.a.y (furniplan.b:3)" in found
    (between,) = cycles(edges, key=unit)
    assert "furniplan.a" in between and "furniplan.b" in between
