"""Start-up: a command imports only what it uses, and the install's warm-up leaves
nothing for a first plan to compile.

Each command runs in a fresh interpreter, as a user's would, and reports the
modules it loaded (``sys.modules`` at its end).
"""

from __future__ import annotations

import json
import lzma
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
PROBE = """
import json, sys
from furniplan.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as e:
    code = e.code
sys.stdout.write("\\nMODULES " + json.dumps(sorted(sys.modules)))
sys.exit(code)
"""
SHIPPED_PLAN = REPO / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"
# The planner's packages, and the statics and simulators only ``--physics`` uses
# (``sequence.plan`` is the plan's record of its sequence: a reader needs it).
PLANNER = ("furniplan.two_arm", "furniplan.staging", "furniplan.sequence.planner",
           "furniplan.statics", "furniplan.sim.physics", "furniplan.sim.steady",
           "furniplan.sim.staged_check", "furniplan.sim.push_check")  # fmt: skip
HEAVY = {"mujoco", "numba", "llvmlite", "matplotlib", "ompl", "coacd", "toppra"}


def modules(*args: str) -> set[str]:
    """The modules ``furniplan ARGS`` loaded, in a fresh interpreter."""
    r = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                       timeout=300, cwd=REPO, check=False)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout.rsplit("\nMODULES ", 1)[1]))


def loaded(*args: str) -> set[str]:
    """The top-level packages ``furniplan ARGS`` loaded, in a fresh interpreter."""
    return {m.split(".")[0] for m in modules(*args)}


def test_help_loads_no_heavy_library() -> None:
    mods = loaded("--help")
    assert not mods & (HEAVY | {"trimesh", "coal", "scipy"}), sorted(mods & HEAVY)


def test_inspect_loads_the_mesh_libraries_alone() -> None:
    mods = loaded("inspect", str(EXAMPLES / "table"), "--units", "mm")
    assert {"trimesh", "coal"} <= mods
    assert not mods & HEAVY, sorted(mods & HEAVY)


def test_a_sequence_plan_loads_neither_mujoco_nor_the_arm_kernels() -> None:
    mods = loaded("plan", str(EXAMPLES / "box"), "--units", "mm", "--no-arms")
    assert "ompl" in mods
    assert not mods & {"mujoco", "numba", "matplotlib", "coacd"}, sorted(mods & HEAVY)


def test_validate_loads_neither_the_planner_nor_its_kernels(tmp_path: Path) -> None:
    """A replay needs MuJoCo and the meshes (from the cache, or loaded by trimesh); the
    planner's packages, its numba kernels, OMPL, TOPP-RA, CoACD and the ``--physics``
    simulators are not loaded for it."""
    plan = tmp_path / "plan.json"
    plan.write_bytes(lzma.decompress(SHIPPED_PLAN.read_bytes()))
    mods = modules("validate", str(plan), "--blueprint", str(EXAMPLES / "box"))
    packages = {m.split(".")[0] for m in mods}
    assert "mujoco" in packages
    assert not packages & {"numba", "llvmlite", "ompl", "toppra", "coacd"}, sorted(packages)
    planner = {m for m in mods if any(m == p or m.startswith(p + ".") for p in PLANNER)}
    assert not planner, sorted(planner)


@pytest.mark.slow
def test_after_the_warm_up_a_plan_compiles_no_kernel(tmp_path: Path) -> None:
    """The install's warm-up (``python -m furniplan.warm``) into an empty numba cache,
    then a plan of another model with both arms: numba saves nothing new, so the
    plan only loaded kernels compiled by the warm-up."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "NUMBA_DEBUG_CACHE": "1"}
    run = {"capture_output": True, "text": True, "timeout": 1200, "cwd": REPO, "env": env}
    r = subprocess.run([sys.executable, "-m", "furniplan.warm"], check=False, **run)
    assert r.returncode == 0, r.stderr
    assert "[cache] data saved" in r.stdout + r.stderr, "the warm-up compiled nothing"
    r = subprocess.run([sys.executable, "-m", "furniplan.cli", "plan", str(EXAMPLES / "table"),
                        "--units", "mm", "--quiet"], check=False, **run)  # fmt: skip
    assert r.returncode == 0, r.stderr
    saved = [ln for ln in (r.stdout + r.stderr).splitlines() if "[cache] data saved" in ln]
    assert not saved, "compiled after the warm-up:\n" + "\n".join(saved)


def test_the_warm_up_writes_the_bytecode_of_every_module() -> None:
    """``warm.compile_modules`` leaves a current ``.pyc`` beside each furniplan module,
    even in an interpreter that writes none itself."""
    import importlib.util

    import furniplan
    from furniplan.warm import compile_modules

    assert compile_modules()
    for source in Path(furniplan.__file__).parent.rglob("*.py"):
        assert Path(importlib.util.cache_from_source(str(source))).is_file(), source


def test_validate_of_a_plan_made_here_loads_no_mesh_library(tmp_path: Path) -> None:
    """The plan command keeps the assembly and its convex pieces in the cache; the
    replay of its plan reads them back, and loads neither trimesh, SciPy nor coal."""
    env = {**os.environ, "FURNIPLAN_CACHE_DIR": str(tmp_path / "cache")}
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-c", PROBE, "plan", str(EXAMPLES / "box"), "--units",
                        "mm", "--out", str(out)], capture_output=True, text=True, timeout=300,
                       cwd=REPO, env=env, check=False)  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-c", PROBE, "validate", str(out / "plan.json")],
                       capture_output=True, text=True, timeout=300, cwd=REPO, env=env,
                       check=False)  # fmt: skip
    assert r.returncode == 0, r.stderr
    packages = {m.split(".")[0] for m in json.loads(r.stdout.rsplit("\nMODULES ", 1)[1])}
    assert "mujoco" in packages
    assert not packages & {"trimesh", "scipy", "coal", "networkx"}, sorted(packages)
