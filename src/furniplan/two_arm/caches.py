"""``PlanCaches``: what the planning of one order keeps across its attempts, each
keyed by everything its answer depends on (the planning is deterministic, so an
attempt that asks again gets the same answer)."""

from __future__ import annotations

from dataclasses import dataclass, field

from furniplan.statics import Verdict


@dataclass(eq=False)
class PlanCaches:
    """next_arm: the next arm's sampled finishing paths by (part, arm, grasp)
    (``next_arm.py``); hold_grasps: grasps to hold placed parts with, by (tool,
    parts placed, next part) (``regrasp.py``); steady: whether a partial assembly
    stays put, by (parts placed, part held, part inserted) (``steadiness.py``);
    staged_parts: where the parts wait (``arm_staging.stage_for``), each part's spot
    (or why none) by its and the earlier parts' (name, arm, grasp) (``StagingFloor.
    memo``), shared by stagings whose later grasps differ. The
    placements themselves are kept in a ``StepCache``."""

    staged_parts: dict[bytes, object] = field(default_factory=dict)
    next_arm: dict[tuple[str, str, bytes, float], tuple[tuple, int]] = field(default_factory=dict)
    hold_grasps: dict[tuple[str, tuple[str, ...], str], list] = field(default_factory=dict)
    steady: dict[tuple[frozenset[str], frozenset[str], str | None], Verdict] = field(
        default_factory=dict
    )
