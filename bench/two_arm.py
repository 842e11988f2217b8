"""Benchmark of the two-arm planner: full plans of the shipped examples.

Prints per example: the outcome, time per phase, RRT queries and collision
checks per second. Run: ``.venv/bin/python bench/two_arm.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

from furniplan.assembly.planner import plan_two_arm_assembly
from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.sequence.planner import plan_disassembly

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def main() -> None:
    print(f"{'model':<10} {'outcome':<10} {'total s':>8} {'rrt':>5} {'checks/s':>9}  phases")
    for name in ("box", "table", "bookshelf"):
        assembly = load_assembly(EXAMPLES / name, units="mm")
        config = PlanConfig(orientation="auto")
        dp = plan_disassembly(assembly, config)
        t0 = time.perf_counter()
        try:
            plan = plan_two_arm_assembly(assembly, dp, config=config)
            stats, outcome = plan.stats, "planned"
        except NoPlanPossible as err:
            stats, outcome = {}, "no-plan"
            print(f"  {name}: {err.reason[:200]}")
        total = time.perf_counter() - t0
        phases = " ".join(f"{k[5:-2]}={v:.2f}" for k, v in stats.items() if k.startswith("time_"))
        checks = stats.get("collision_checks", 0.0)
        print(
            f"{name:<10} {outcome:<10} {total:8.2f} {int(stats.get('rrt_queries', 0)):5d} "
            f"{checks / max(total, 1e-9):9.0f}  {phases}"
        )


if __name__ == "__main__":
    main()
