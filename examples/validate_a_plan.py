"""Replay a plan.json in MuJoCo with its assembly, and check it.

    python examples/validate_a_plan.py [PLAN] [--physics]   # default: out/box/plan.json

The assembly is reloaded from where the plan says it was read. Exit 0 when
the replay finds no collision, pose error or joint-limit violation, 4 when it
does. Uses only ``import furniplan``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import furniplan


def main(argv: list[str]) -> int:
    physics = "--physics" in argv
    args = [a for a in argv if a != "--physics"]
    path = Path(args[0]) if args else Path("out/box/plan.json")
    try:
        plan, assembly = furniplan.load_plan_and_assembly(path)
    except furniplan.BlueprintError as e:
        print(f"error: {e}")
        return 1
    report = furniplan.validate_plan(plan, assembly, physics=physics)
    print(report.summary())
    return 0 if report.ok else 4


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
