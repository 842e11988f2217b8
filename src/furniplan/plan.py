"""``Plan``: the whole two-arm assembly plan, as frozen values.

Times are seconds from the start of the plan; joint values radians; poses
(4, 4) homogeneous matrices in the world frame, metres.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.grasps.grasp import Grasp
from furniplan.sequence.plan import DisassemblyPlan

PLAN_FORMAT_VERSION = "3.2"
READABLE_VERSIONS = ("1.0", "2.0", "2.1", "2.2", "2.3", "3.0", "3.1", "3.2")
"""Versions ``read_plan`` reads: 3.2 records tool changes (``tool_change`` events, the
``dock`` and ``change`` segments, each step's tools and every tool an arm carries);
3.0 names tool events ``grip``/``ungrip`` for every tool
and records the blueprint's scale; 2.3 records each arm's model and the whole cell, and
stores the blueprint's path relative to the plan file (``io.plan_paths``); 2.1 fixes
the part frame to the body; 2.0 adds ``plan_id``; older files still read
(``io.plan_versions``)."""

SEGMENT_KINDS = (
    "transit", "approach", "lift", "carry", "insert", "hold", "release", "retract", "dock",
    "change",
)  # fmt: skip
"""``dock``: straight along the flange's axis onto a tool changer's dock or up off it;
``change``: still at the dock while the changer swaps the tool (3.2)."""
CARRIED_KINDS = ("lift", "carry", "insert")
"""The segments in which the placing arm's tool bears the part it places."""
EVENT_KINDS = ("grip", "ungrip", "hold", "release", "tool_change")
"""``grip``: the arm's tool takes the part (a cup's vacuum on, jaws closing); ``ungrip``:
it lets go; ``hold``/``release``: the arm starts/stops holding the assembly still;
``tool_change``: the arm, docked at its tool changer, leaves one tool and takes
another (3.2)."""

# What each tool does at a grip or ungrip, in its own words (pages, exports).
TOOL_WORDS = {
    "suction": {"grip": "suction on", "ungrip": "suction off"},
    "parallel": {"grip": "close jaws on", "ungrip": "open jaws from"},
}


@dataclass(frozen=True, eq=False)
class Segment:
    """One motion of one arm.

    arm: "A" or "B".
    kind: one of SEGMENT_KINDS.
    times: (k,) float, seconds, strictly increasing.
    q: (k, 6) float, joint positions at those times, radians.
    part: the part attached to the arm's tool during the segment, or None.
    """

    arm: str
    kind: str
    times: NDArray[np.float64]
    q: NDArray[np.float64]
    part: str | None = None

    @property
    def start_s(self) -> float:
        return float(self.times[0])

    @property
    def end_s(self) -> float:
        return float(self.times[-1])


@dataclass(frozen=True)
class Event:
    """Something that happens at an instant: one of EVENT_KINDS.

    width_m: on a "hold" by parallel jaws, the part's width between the pads
    (0 otherwise, and for a hold with the placing step's own grasp).
    On a "tool_change": ``from_tool`` and ``tool``, the specs of the tool left on the
    stand and of the one taken ("suction:30", "2f85"), ``duration_s`` how long the arm
    stays docked for it (the changer's ``change_s``), ``part`` the part the new tool
    is for (the arm's next pick)."""

    time_s: float
    arm: str
    kind: str
    part: str
    width_m: float = 0.0
    tool: str = ""
    from_tool: str = ""
    duration_s: float = 0.0


@dataclass(frozen=True, eq=False)
class Step:
    """Placing one part: the assemble arm brings it home while the other holds.

    index: 0-based position in the assembly order.
    part: the part placed.
    arm: the arm that places it ("A" or "B").
    hold_arm: the arm holding the assembly meanwhile, gripping placed part
        ``held_part``; or None: unheld, ``unheld`` saying why (the first part, or the
        proof that the parts placed stay put without a holder). fasten: when held,
        why the step relies on the placed parts being fastened (what would move
        unfastened: the paper's assumption that each part is fastened once home);
        "" when they stay put unfastened.
    grasp: how the placing arm holds the part.
    T_world_staged: (4, 4) float, where the part waits before it is picked.
    segments: the placing arm's motions in order (transit, approach, lift,
        carry, insert) and the other arm's (release, retract, hold).
    start_s, end_s: the step's time span.
    staged_tip_deg: how far the staged part must be tilted before it falls
        (``staging/resting.py``); None in plans written before it was recorded.
    rack: the walls of the rack the part waits in, when the bare floor would not
        hold it steady (``staging/rack.py``); empty when it lies on the floor. A
        rack stands from the start of the plan to its end.
    tools: arm → the spec of the tool it carries once the step's tool changes are
        done (the placing arm's for the part); empty in plans without tool changes.
    """

    index: int
    part: str
    arm: str
    hold_arm: str | None
    grasp: Grasp
    T_world_staged: NDArray[np.float64]
    segments: tuple[Segment, ...]
    start_s: float
    end_s: float
    held_part: str | None = None
    unheld: str = ""
    fasten: str = ""
    staged_tip_deg: float | None = None
    rack: tuple[RackWall, ...] = ()
    tools: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class RackWall:
    """One wall of a staging rack, a fixed box: T_world_box (4, 4) float, its centre
    and axes; half_extents_m (3,) float, half its size along them."""

    name: str
    T_world_box: NDArray[np.float64]
    half_extents_m: NDArray[np.float64]


@dataclass(frozen=True)
class ToolChoice:
    """How the arms' tools were picked (``--tool auto``): ``chosen``, as ``--tool``
    gives it ("A=suction:30,B=2f85"); ``rejected``: the pairs tried before, each
    (tools, status — "impossible", "budget" or "timeout" — and why)."""

    chosen: str
    rejected: tuple[tuple[str, str, str], ...] = ()


@dataclass(frozen=True, eq=False)
class Plan:
    """A complete assembly plan, or the record that there is none.

    status: "planned" or "no-plan".
    reason: why there is no plan (empty when planned).
    assembly: the assembly's name; source: where it was loaded from.
    arm_model: "ur5", ...; T_world_base: arm name → (4, 4) base pose.
    arm_models: arm name → its model, for every arm (2.3; empty: each arm is
        ``arm_model``).
    cell: the whole cell as a cell file describes it (``robot.cell_record``; 2.3;
        None: the paper's).
    tool_length_m, cup_diameter_m: the vacuum tool of arms without a ``tools`` entry.
    tools: arm → its tool as recorded in plan.json (``Tool.to_dict``), at the start
        of the plan.
    arm_tools: arm → every tool it carries in the plan, spec → record, in the order
        it first takes them (3.2; empty: each arm keeps its one tool of ``tools``).
    tool_choice: how those tools were picked, when the planner picked them.
    blueprint_units: the unit the blueprint's files were read in ("mm", "cm", "m":
        ``--units`` or its guess; 3.0), None when not recorded.
    blueprint_scale: the factor the model was enlarged by (``--scale``; 3.1).
    density_kg_m3: the parts' density, their masses' source (``--density``; 3.1).
    vacuum_kpa: the cups' vacuum the plan holds its parts with (``--vacuum``; 3.1),
        None when it set its cups no limit.
    disassembly: the sequence the plan follows (None without one).
    steps: the placements, in assembly order (empty for ``--no-arms``).
    events: tool and hold events, in time order.
    stats: counters and times per phase.
    """

    status: str
    assembly: str
    source: str
    arm_model: str
    T_world_base: dict[str, NDArray[np.float64]]
    disassembly: DisassemblyPlan | None
    steps: tuple[Step, ...] = ()
    events: tuple[Event, ...] = ()
    reason: str = ""
    stats: dict[str, float] = field(default_factory=dict)
    tool_length_m: float = TOOL_LENGTH_M
    cup_diameter_m: float = CUP_DIAMETER_M
    tools: dict[str, dict[str, object]] = field(default_factory=dict)
    tool_choice: ToolChoice | None = None
    arm_models: dict[str, str] = field(default_factory=dict)
    cell: dict[str, Any] | None = None
    blueprint_units: str | None = None
    blueprint_scale: float = 1.0
    density_kg_m3: float = 700.0
    vacuum_kpa: float | None = None
    arm_tools: dict[str, dict[str, dict[str, object]]] = field(default_factory=dict)

    def model_of(self, arm: str) -> str:
        """The model of ``arm`` ("ur5", ...)."""
        return self.arm_models.get(arm, self.arm_model)

    def tool_kind(self, arm: str, time_s: float | None = None) -> str:
        """The kind of ``arm``'s tool, "suction" or "parallel" (a cup without a record),
        at the start or at ``time_s``."""
        record = self.tools.get(arm, {}) if time_s is None else self.tool_at(arm, time_s)
        return str(record.get("kind", "suction"))

    @property
    def tool_changes(self) -> tuple[Event, ...]:
        """The plan's tool changes, in time order."""
        return tuple(e for e in self.events if e.kind == "tool_change")

    def tool_spec_at(self, arm: str, time_s: float) -> str | None:
        """The spec of ``arm``'s tool at ``time_s``: the one it took at its last change
        done by then (docked, it keeps the old one until the change ends); None for the
        tool it starts with in a plan that records no specs (no change)."""
        spec = next(iter(self.arm_tools.get(arm, {})), None)
        for e in self.tool_changes:
            if e.arm == arm and e.time_s + e.duration_s <= time_s + 1e-9:
                spec = e.tool
        return spec

    def tool_at(self, arm: str, time_s: float) -> dict[str, object]:
        """The record (``Tool.to_dict``) of ``arm``'s tool at ``time_s``."""
        spec = self.tool_spec_at(arm, time_s)
        records = self.arm_tools.get(arm, {})
        if spec is None or spec not in records:
            return dict(self.tools.get(arm, {}))
        return dict(records[spec])

    def tool_records(self, arm: str) -> dict[str, dict[str, object]]:
        """Every tool ``arm`` carries in the plan, spec → record, the first its tool at
        the start ("" the key of the one tool of a plan without changes)."""
        if self.arm_tools.get(arm):
            return {k: dict(v) for k, v in self.arm_tools[arm].items()}
        return {"": dict(self.tools[arm])} if arm in self.tools else {}

    def event_words(self, event: Event) -> str:
        """The event as the arm's tool does it: "suction on left", "close jaws on rail";
        a change: "change tool suction:30 → 2f85 (for rod)"."""
        if event.kind == "tool_change":
            return f"change tool {event.from_tool} → {event.tool} (for {event.part})"
        kind = self.tool_kind(event.arm, event.time_s)
        words = TOOL_WORDS.get(kind, {}).get(event.kind, event.kind)
        return f"{words} {event.part}"

    @property
    def duration_s(self) -> float:
        return max((s.end_s for s in self.steps), default=0.0)

    def segments(self, arm: str) -> tuple[Segment, ...]:
        """All of one arm's segments in time order."""
        segs = [seg for step in self.steps for seg in step.segments if seg.arm == arm]
        return tuple(sorted(segs, key=lambda s: s.start_s))
