"""Small modules and functions: no module of ``src/furniplan`` over 400 lines, no
function over 80 lines, none taking over six parameters (``self`` aside). The numba
kernels are the exceptions named here: they take arrays unpacked by design, and the
validity kernel's loop measured slower split."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "furniplan"
KERNELS = ("ik_kernels.py", "pose_kernels.py", "primitives.py", "reach_kernels.py",
           "validity_kernel.py")  # fmt: skip
LONG_KERNEL = ("validity_kernel.py", "check_configs")


def _functions(path: Path) -> list[ast.FunctionDef | ast.AsyncFunctionDef]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)]


def _parameters(f: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = f.args
    names = [*a.posonlyargs, *a.args, *a.kwonlyargs, *filter(None, (a.vararg, a.kwarg))]
    return len(names) - (1 if a.args and a.args[0].arg in ("self", "cls") else 0)


def test_no_module_over_400_lines():
    long = [f"{p.relative_to(SRC)}: {n}" for p in sorted(SRC.rglob("*.py"))
            if (n := p.read_text(encoding="utf-8").count("\n")) > 400]  # fmt: skip
    assert not long, long


def test_no_function_over_80_lines():
    long = [
        f"{p.relative_to(SRC)}:{f.lineno} {f.name}: {f.end_lineno - f.lineno + 1}"
        for p in sorted(SRC.rglob("*.py"))
        for f in _functions(p)
        if (f.end_lineno or f.lineno) - f.lineno + 1 > 80 and (p.name, f.name) != LONG_KERNEL
    ]
    assert not long, long


def test_no_function_takes_over_six_parameters():
    many = [
        f"{p.relative_to(SRC)}:{f.lineno} {f.name}: {_parameters(f)}"
        for p in sorted(SRC.rglob("*.py"))
        if p.name not in KERNELS
        for f in _functions(p)
        if _parameters(f) > 6
    ]
    assert not many, many
