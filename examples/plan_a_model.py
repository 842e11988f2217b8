"""Plan a model with both arms and write its files: plan.json, plan.html and the figures.

    python examples/plan_a_model.py [BLUEPRINT] [OUT]   # default: examples/box, out/box

Uses only the public API, ``import furniplan``. ``--no-arms`` stops after the
assembly sequence (a fraction of a second for the box).
"""

from __future__ import annotations

import sys
from pathlib import Path

import furniplan

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    arms = "--no-arms" not in argv
    args = [a for a in argv if a != "--no-arms"]
    blueprint = Path(args[0]) if args else HERE / "box"
    out = Path(args[1]) if len(args) > 1 else Path("out") / blueprint.name
    config = furniplan.PlanConfig(seed=0, timeout_s=300.0)
    try:
        plan = furniplan.plan_path if arms else furniplan.sequence_path
        outcome = plan(blueprint, units="mm", config=config)
    except furniplan.NoPlanPossible as e:
        print(f"No Plan Possible: {e}")
        return 2
    except furniplan.PlanningTimeout as e:
        print(f"no plan found in time: {e}")
        return 3
    plan = outcome.plan
    order = plan.disassembly.assembly_order if plan.disassembly else ()
    print(f"{plan.assembly}: {plan.status}, assembly order {', '.join(order)}")
    if plan.steps:
        print(f"{len(plan.steps)} placements by two arms in {plan.duration_s:.1f} s")
    written = furniplan.write_outputs(plan, outcome.assembly, out)
    for path in written.paths:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
