"""Benchmark of the two-arm planner, fast validity against the exact mode.

Per example (box, table, bookshelf, each in the pose the default orientation
gives) and validity mode: the outcome, ``plan_two_arm_assembly`` seconds and
the whole ``furniplan plan`` command's beside it (fast mode), microseconds per
configuration checked, checks, restarts, regrasps, the seconds and checks of
the RRT-Connect queries among them (joint paths that were not a free straight
line, from their results), and the plan's cycle time
with the cycle time of the corner-stopping timing beside it (and how much
shorter the plan's is). Then the "ten
parts" scene: the table's last step (its other parts placed, the last one
carried, the other arm holding), the same configurations checked one by one
and in one batch in both modes. Ratios are against the exact mode of the same
run. Run: ``.venv/bin/python bench/two_arm.py [--no-exact] [box table bookshelf]``.
"""

from __future__ import annotations

import argparse
import contextlib
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import FurniplanError
from furniplan.geometry.contacts import analyse_contacts
from furniplan.plan import Plan
from furniplan.robot.workcell import default_workcell
from furniplan.sequence.planner import plan_disassembly
from furniplan.two_arm import arm_motion
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.planner import plan_two_arm_assembly
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.scene import ArmScene, CheckSettings, Held, Layout

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("box", "table", "bookshelf")


def _cycle_s(plan: Plan) -> float:
    return max(float(s.times[-1]) for step in plan.steps for s in step.segments)


def _command_s(name: str) -> float:
    """Wall time of the whole ``furniplan plan`` command, outputs included."""
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "furniplan.cli", "plan", str(ROOT / "examples" / name),
             "--units", "mm", "--quiet", "--out", f"{out}/plan"],
            check=False, capture_output=True,
        )  # fmt: skip
        return time.perf_counter() - t0


@contextlib.contextmanager
def _rrt_totals() -> Iterator[dict[str, float]]:
    """Seconds and checks of the RRT-Connect queries run inside, summed from their
    ``MotionResult`` (the joint-path function the arm level calls, wrapped)."""
    totals = {"rrt_s": 0.0, "rrt_checks": 0.0}
    query = arm_motion.plan_joint_path

    def counted(*args, **kwargs):
        result = query(*args, **kwargs)
        if result.rrt:
            totals["rrt_s"] += result.time_s
            totals["rrt_checks"] += result.checks
        return result

    arm_motion.plan_joint_path = counted
    try:
        yield totals
    finally:
        arm_motion.plan_joint_path = query


def _plan(name: str, config: PlanConfig) -> tuple[str, float, Plan | None, dict]:
    assembly = load_assembly(ROOT / "examples" / name, units="mm")
    sequence = plan_disassembly(assembly, config)
    t0 = time.perf_counter()
    with _rrt_totals() as rrt:
        try:
            plan = plan_two_arm_assembly(assembly, sequence, config=config)
        except FurniplanError as err:
            return f"{type(err).__name__}", time.perf_counter() - t0, None, rrt
    return "planned", time.perf_counter() - t0, plan, {**plan.stats, **rrt}


def plans(names: list[str], modes: list[str]) -> dict[str, Plan]:
    print(
        f"{'model':<10} {'mode':<6} {'outcome':<8} {'plan s':>7} {'exact/':>6} {'cmd s':>6} "
        f"{'us/cfg':>7} {'checks':>8} {'restarts':>8} {'regrasps':>8} {'rrt s':>6} "
        f"{'rrt chk':>8} {'cycle s':>8} "
        f"{'corners s':>9} {'shorter':>7}"
    )
    fast_plans: dict[str, Plan] = {}
    for name in names:
        base = PlanConfig()
        seconds: dict[str, float] = {}
        for mode in modes:
            outcome, secs, plan, stats = _plan(name, replace(base, validity=mode))
            seconds[mode] = secs
            checks = stats.get("collision_checks", 0.0)
            ratio = seconds.get("exact", np.nan) / secs
            cmd = cycle = corners = np.nan
            if plan is not None:
                cycle = _cycle_s(plan)
            if mode == "fast":
                cmd = _command_s(name)
                corner_plan = _plan(name, replace(base, timing="corners"))[2]
                corners = np.nan if corner_plan is None else _cycle_s(corner_plan)
                if plan is not None:
                    fast_plans[name] = plan
            print(
                f"{name:<10} {mode:<6} {outcome:<8} {secs:7.1f} {ratio:6.2f} {cmd:6.1f} "
                f"{secs / max(checks, 1) * 1e6:7.1f} {int(checks):8d} "
                f"{int(stats.get('restarts', 0)):8d} {int(stats.get('regrasps', 0)):8d} "
                f"{stats.get('rrt_s', np.nan):6.2f} {int(stats.get('rrt_checks', 0)):8d} "
                f"{cycle:8.1f} {corners:9.1f} {1.0 - cycle / corners:7.0%}",
                flush=True,
            )
    return fast_plans


def ten_parts(plan: Plan | None) -> None:
    """µs per configuration in the table's last step, one by one and batched."""
    assembly = load_assembly(ROOT / "examples" / "table", units="mm")
    config = PlanConfig()
    sequence = plan_disassembly(assembly, config)
    order = sequence.assembly_order
    last = order[-1]
    placed = {n: sequence.finishing_path(n)[-1] for n in order[:-1]}
    contacts = analyse_contacts(assembly, config.tolerances)
    motion = ArmMotion(Problem.build(assembly, contacts, sequence, default_workcell(), config))
    problem = motion.problem
    rng = np.random.default_rng(0)
    if plan is not None:
        qs = np.concatenate([s.q for step in plan.steps for s in step.segments if s.arm == "A"])
    else:
        qs = rng.uniform(-np.pi, np.pi, size=(2000, 6))
    grasp = np.eye(4)
    grasp[2, 3] = problem.shapes[last].radius_m
    print(f"\nten parts: {len(placed)} placed, {last!r} carried, {len(qs)} configurations")
    print(f"{'mode':<6} {'one by one us':>14} {'batched us':>11} {'exact/mode':>10}")
    times = {}
    for mode in ("exact", "fast"):
        layout = Layout(problem.workcell.home("B"), placed, held=Held(last, grasp, free=True))
        settings = CheckSettings(motion.stats.counters, validity=mode)
        scene = ArmScene(motion.arms["A"], motion.arms["B"], problem.shapes, layout, settings)
        scene(qs[0])
        t0 = time.perf_counter()
        verdicts = [scene(q) for q in qs]
        one = (time.perf_counter() - t0) / len(qs) * 1e6
        free = qs[np.array(verdicts)]
        t0 = time.perf_counter()
        scene.first_invalid(free)
        batched = (time.perf_counter() - t0) / max(len(free), 1) * 1e6
        times[mode] = batched
        ratio = times["exact"] / batched
        print(f"{mode:<6} {one:14.1f} {batched:11.1f} {ratio:9.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("models", nargs="*", help=f"some of {', '.join(MODELS)} (default all)")
    parser.add_argument("--no-exact", action="store_true", help="skip the exact-mode plans")
    args = parser.parse_args()
    modes = ["fast"] if args.no_exact else ["exact", "fast"]
    fast = plans(list(args.models) or list(MODELS), modes)
    ten_parts(fast.get("table"))


if __name__ == "__main__":
    main()
