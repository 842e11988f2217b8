"""Benchmark of the two-arm planner: full plans of the shipped examples.

Prints per example: the outcome, wall time, RRT queries, collision checks and
checks per second, restarts, regrasps, orders that failed, and time per
phase. Run: ``.venv/bin/python bench/two_arm.py [box table bookshelf ...]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from furniplan.assembly.planner import plan_two_arm_assembly
from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.sequence.planner import plan_disassembly

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = (("box", "as-is"), ("table", "as-is"), ("table", "auto"), ("bookshelf", "as-is"))


def main(names: list[str]) -> None:
    head = f"{'model':<16} {'outcome':<8} {'total s':>8} {'rrt':>4} {'checks':>7} {'checks/s':>8}"
    print(f"{head} {'restarts':>8} {'regrasps':>8} {'orders':>6}  phases (s)")
    for name, orientation in CASES:
        if names and name not in names:
            continue
        assembly = load_assembly(EXAMPLES / name, units="mm")
        config = PlanConfig(orientation=orientation)
        dp = plan_disassembly(assembly, config)
        t0 = time.perf_counter()
        try:
            plan = plan_two_arm_assembly(assembly, dp, config=config)
            stats, outcome = dict(plan.stats), "planned"
        except NoPlanPossible as err:
            stats, outcome = {}, "no-plan"
            print(f"  {name}: {err.reason[:300]}")
        total = time.perf_counter() - t0
        phases = " ".join(
            f"{k[5:-2]}={v:.1f}" for k, v in sorted(stats.items()) if k.startswith("time_")
        )
        checks = stats.get("collision_checks", 0.0)
        label = f"{name} ({orientation})"
        print(
            f"{label:<16} {outcome:<8} {total:8.1f} {int(stats.get('rrt_queries', 0)):4d} "
            f"{int(checks):7d} {checks / max(total, 1e-9):8.0f} "
            f"{int(stats.get('restarts', 0)):8d} {int(stats.get('regrasps', 0)):8d} "
            f"{int(stats.get('orders_failed', 0)):6d}  {phases}",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:])
