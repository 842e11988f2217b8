"""Run ``furniplan ARGS`` from a given tree with its stages timed from outside, so a
tree older than the phase clock is split into the same phases as this one.

    python bench/phase_shim.py SPLIT.json ARGS...    (with PYTHONPATH at the tree's src)

The clock is this tree's ``phase_clock.py``, loaded by path. As each module of
``STAGES`` is imported, before anything else can bind them, the functions doing
a phase's work in it are replaced by the same functions timed: the places this
tree's own stages time themselves (here they are timed twice, which counts the
same: a phase inside itself is still itself). Nothing is imported that the
command would not import, so "other" (imports among it) is the tree's own. The
split is written to SPLIT.json as the command ends; the exit code is the
command's.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import json
import sys
import time
from pathlib import Path
from types import ModuleType

_SPEC = importlib.util.spec_from_file_location(
    "bench_phase_clock", Path(__file__).resolve().parents[1] / "src/furniplan/phase_clock.py"
)
assert _SPEC is not None and _SPEC.loader is not None
clock = sys.modules["bench_phase_clock"] = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(clock)

# Module → (attribute, phase) of the functions defined there; "Class.method" for a method.
STAGES = {
    "furniplan.blueprint.load": (("load_assembly", "load"),),
    "furniplan.geometry.contacts": (("analyse_contacts", "contacts"),),
    "furniplan.sequence.planner": (("plan_disassembly", "sequence"),),
    "furniplan.grasps.tool_grasps": (("tool_grasps", "grasps"), ("no_tool_grasp_proof", "grasps")),
    "furniplan.staging.staging": (("stage_parts", "staging"),),
    "furniplan.two_arm.graspable": (("check_graspable", "grasps"),),
    "furniplan.two_arm.timeline": (("Timeline.line", "timing"), ("Timeline.path", "timing")),
    "furniplan.two_arm.planner": (("plan_two_arm_assembly", "arms"),),
    "furniplan.two_arm.orchestrator": (("plan_poses", "arms"),),
    "furniplan.two_arm.hold_reach": (("_hold_motion", "arms"), ("_holds", "arms")),
    "furniplan.io.plan_outputs": (("write_outputs", "outputs"),),
    "furniplan.io.plan_files": (("load_plan_and_assembly", "load"),),
    "furniplan.sim.validate": (("validate_plan", "validation"),),
}


def _time_stages(module: ModuleType) -> None:
    """Time the stages of ``module``; one a tree does not have is left out."""
    for attr, phase in STAGES[module.__name__]:
        owner: object = module
        *path, name = attr.split(".")
        for step in path:
            owner = getattr(owner, step, None)
        if owner is not None and hasattr(owner, name):
            setattr(owner, name, clock.timed(phase)(getattr(owner, name)))


class _Hook(importlib.abc.MetaPathFinder):
    """Finds a module of ``STAGES`` as the other finders do, and times its stages
    right after it runs (before the module importing it binds any name from it)."""

    def find_spec(self, name, path, target=None):  # type: ignore[no-untyped-def]
        if name not in STAGES:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None and spec.loader is not None:
                run = spec.loader.exec_module

                def exec_module(module: ModuleType, run=run) -> None:  # type: ignore[no-untyped-def]
                    run(module)
                    _time_stages(module)

                spec.loader.exec_module = exec_module  # type: ignore[method-assign]
                return spec
        return None


def main() -> int:
    started = time.monotonic()
    out, argv = Path(sys.argv[1]), sys.argv[2:]
    sys.meta_path.insert(0, _Hook())
    clock.start(started)
    from furniplan.cli import main as furniplan

    try:
        code = furniplan(argv)
    finally:
        split = clock.split()
        out.write_text(json.dumps({"phase_s": split.to_dict(), "wall_s": split.wall_s}))
    return code


if __name__ == "__main__":
    sys.exit(main())
