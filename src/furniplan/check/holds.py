"""The holds of a two-arm plan: after the first step, while a part is inserted,
another arm grips a part placed before it, from before the insertion starts until it
ends; or the step says why it needs no holder."""

from __future__ import annotations

from collections.abc import Sequence

from furniplan.check.grips import Grip
from furniplan.plan import Plan


def check_holds(plan: Plan, grips: Sequence[Grip]) -> list[str]:
    """What is wrong with the plan's holds (empty when every step is held, or unheld
    with its reason)."""
    out: list[str] = []
    placed: list[str] = []
    for step in plan.steps:
        inserts = [s for s in step.segments if s.arm == step.arm and s.kind == "insert"]
        if not inserts:
            out.append(f"step {step.index + 1}: no insert motion of part {step.part!r}")
        elif step.hold_arm is not None:
            t0, t1 = inserts[0].start_s, inserts[-1].end_s
            if step.hold_arm == step.arm or step.held_part not in placed:
                out.append(
                    f"step {step.index + 1}: arm {step.hold_arm} is to hold {step.held_part!r}, "
                    "which is not a part placed before by another arm"
                )
            elif not any(
                g.arm == step.hold_arm and g.part == step.held_part and g.t_on <= t0
                and g.t_off >= t1
                for g in grips
            ):  # fmt: skip
                out.append(
                    f"step {step.index + 1}: arm {step.hold_arm} does not grip "
                    f"{step.held_part!r} all through the insertion of {step.part!r} "
                    f"({t0:.2f} to {t1:.2f} s)"
                )
        elif placed and not step.unheld:
            out.append(
                f"step {step.index + 1}: nothing holds the assembly as {step.part!r} comes "
                "home, and the plan gives no reason"
            )
        placed.append(step.part)
    return out
