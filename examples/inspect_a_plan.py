"""Read a plan.json back and print what it does, step by step.

    python examples/inspect_a_plan.py [PLAN]   # default: out/box/plan.json

Make one first with ``examples/plan_a_model.py``. Uses only ``import furniplan``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import furniplan


def main(argv: list[str]) -> int:
    path = Path(argv[0]) if argv else Path("out/box/plan.json")
    try:
        plan = furniplan.read_plan(path)  # checked against the format's schema first
    except furniplan.BlueprintError as e:
        print(f"error: {e}")
        return 1
    print(f"{plan.assembly} ({plan.source}): {plan.status}")
    if plan.reason:
        print(f"  reason: {plan.reason}")
    seq = plan.disassembly
    if seq is not None:
        print(f"  sequence: {seq.strategy} strategy, {seq.contact_rule} contact rule")
        for part in seq.assembly_order:
            path_ = seq.path(part)
            print(f"    {part}: finishing path {path_.kind}, {len(path_.poses)} poses")
    for step in plan.steps:
        hold = f", {step.hold_arm} holds" if step.hold_arm else ""
        print(
            f"  step {step.index}: arm {step.arm} places {step.part}{hold}, "
            f"{step.start_s:.1f}-{step.end_s:.1f} s, {len(step.segments)} motions"
        )
    if plan.steps:
        print(f"  {len(plan.events)} tool events; the plan lasts {plan.duration_s:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
