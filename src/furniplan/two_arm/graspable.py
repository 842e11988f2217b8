"""Refuse at once a part that no tool on the arms can grasp, whatever the order.

Each part is tried alone, far above the floor, with every tool the arms
carry: with nothing placed around it and no floor under it, a part without a
grasp has none in any assembly order or orientation, so searching orders
cannot help. The refusal names the part and each tool's numbers. It is a
proof (``NoPlanPossible``, exit 2) only when every tool's reason is a fact of
the part and the tool (no flat face wide enough for the cup, no opposite faces
within the stroke, heavier than the grip holds); when some tool only ran out
of the grasps it samples (every one tried collides), it is ``BudgetExhausted``
(exit 3), saying what was tried.

A grasp is of use only if the part can wait on the floor to be picked with it
(``staging.resting_rotation``: stable, the tool's way in clear of the floor),
which depends on the part and the grasp alone, not on the order or the
orientation: a part with no such grasp by any tool is refused the same way, as
exit 3 (the grasps tried are a sample).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, TypeGuard, runtime_checkable

import numpy as np

from furniplan import phase_clock
from furniplan.config import PlanConfig
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.grasps.grasp import GraspCandidate
from furniplan.grasps.grasp_options import GraspOptions
from furniplan.grasps.tool_grasps import friction_of, no_tool_grasp_proof, tool_grasps
from furniplan.robot.tool import ROBOTIQ_2F85, ParallelJawTool, Tool, VacuumTool
from furniplan.robot.tool_specs import make_tool
from furniplan.robot.workcell import Workcell, default_workcell
from furniplan.staging.resting import NeedsFixture
from furniplan.staging.staging import resting_rotation
from furniplan.staging.staging_limits import StagingLimits

_ALOFT_M = 10.0  # far above the floor: nothing but the part itself is in the way


SMALL_CUP_M = 0.02
"""The smaller cup of the default offer: narrow rails and legs need it."""


def default_offer(config: PlanConfig) -> tuple[Tool, ...]:
    """The default tools ``--tool auto`` chooses from: the cup of ``config.cup_diameter_m``,
    the 20 mm cup and the Robotiq 2F-85."""
    return (VacuumTool(cup_diameter_m=config.cup_diameter_m),
            VacuumTool(cup_diameter_m=SMALL_CUP_M), ROBOTIQ_2F85)  # fmt: skip


def arm_offer(config: PlanConfig, cell: Workcell | None, arm: str) -> tuple[Tool, ...]:
    """The tools ``--tool auto`` may give ``arm``: its cell's offer, else the default."""
    specs = None if cell is None else cell.offer_of(arm)
    if specs is None:
        return default_offer(config)
    return tuple(make_tool(spec, config.cup_diameter_m) for spec in specs)


def tool_offer(config: PlanConfig, cell: Workcell | None = None) -> tuple[Tool, ...]:
    """The tools ``--tool auto`` chooses from: every arm's offer (``arm_offer``; the
    default: the cup of ``config.cup_diameter_m``, the 20 mm cup and the Robotiq 2F-85);
    with the tools fixed, those (each once)."""
    if config.tools is None:
        arms = ("A",) if cell is None else cell.arm_names
        tools = [t for a in arms for t in arm_offer(config, cell, a)]
    else:
        tools = [make_tool(spec, config.cup_diameter_m) for _, spec in config.tools]
    return tuple({t.spec: t for t in tools}.values())


def workcell_for(
    config: PlanConfig, tools: Mapping[str, Tool] | None = None, cell: Workcell | None = None
) -> Workcell:
    """``cell`` (default: the paper's) with ``tools`` (arm → tool), else those ``config``
    names per arm (``--tool``, ``--cup``); with ``--tool auto``, the first tool of each
    arm's offer (the default offer: the cup of ``--cup``)."""
    cup = VacuumTool(cup_diameter_m=config.cup_diameter_m)
    if tools is None and config.tools is not None:
        tools = {a: make_tool(spec, config.cup_diameter_m) for a, spec in config.tools}
    if cell is None:
        return default_workcell(tool=cup, tools=None if tools is None else dict(tools))
    if tools is None:
        tools = {a: arm_offer(config, cell, a)[0] for a in cell.arm_names if cell.offer_of(a)}
    return replace(cell, tool=cup, tools=tuple(tools.items()))


@dataclass(frozen=True)
class PickVerdict:
    """Whether a tool picks a part up from the floor: some grasp of it alone, with which
    it can wait on the floor (``ok``); else why not, and whether that is a fact of the
    part and tool (``proven``) or the end of a sample. ``rack``: it can wait only in a
    staging rack (``why`` says why not on the bare floor)."""

    ok: bool
    why: str = ""
    proven: bool = False
    rack: bool = False


@phase_clock.timed("grasps")
def pick_verdict(part: Part, tool: Tool, config: PlanConfig) -> PickVerdict:
    """Whether ``tool`` picks ``part`` up, the part alone, far above the floor."""
    friction = friction_of(config)
    T = part.T_world_part.copy()
    T[2, 3] += _ALOFT_M
    alone = replace(part, T_world_part=T)
    solo = Assembly(part.name, part.source, (alone,), np.eye(4), "m")
    found = tool_grasps(tool, alone, solo, (), GraspOptions(seed=config.seed, friction=friction))
    if found:
        min_tip = math.degrees(config.tolerances.staged_tip_rad)
        why = _no_rest(tool, alone, found, min_tip, racks=False)
        if why:
            in_rack = _no_rest(tool, alone, found, min_tip, racks=True)
            if not in_rack:
                return PickVerdict(True, why, rack=True)
            why = in_rack
        # The grasps tried are a sample of where it is held: not proven.
        return PickVerdict(not why, why)
    why, sure = no_tool_grasp_proof(tool, alone, solo, present=(), friction=friction)
    return PickVerdict(False, why, sure)


@runtime_checkable
class WorkedOut(Protocol):
    """A mapping whose values are worked out on first use, and that tells which are."""

    def known(self, key: Any) -> Any:
        """The value of ``key`` if worked out, else None (without working it out)."""


def worked_out(values: object) -> TypeGuard[WorkedOut]:
    """``isinstance(values, WorkedOut)`` as typing answers it (a ``known`` that is not
    None), without its structural check's cost: ranking the pairs of tools asks it tens
    of thousands of times (a quarter of a second on the table)."""
    return getattr(values, "known", None) is not None


class PickVerdicts(Mapping[tuple[str, str], PickVerdict]):
    """(part, tool spec) → ``pick_verdict``, each worked out on first use and kept: the
    jaw search takes seconds a part, and the ranking of the pairs of tools
    (``tool_choice``) often needs none of it for a tool it then does not choose."""

    def __init__(self, assembly: Assembly, tools: Sequence[Tool], config: PlanConfig) -> None:
        self._parts = {p.name: p for p in assembly.parts}
        self._tools = {t.spec: t for t in tools}
        self._config = config
        self._known: dict[tuple[str, str], PickVerdict] = {}

    def __getitem__(self, key: tuple[str, str]) -> PickVerdict:
        verdict = self._known.get(key)
        if verdict is None:
            part, spec = key
            verdict = pick_verdict(self._parts[part], self._tools[spec], self._config)
            self._known[key] = verdict
        return verdict

    def __iter__(self) -> Iterator[tuple[str, str]]:
        return ((p, t) for p in self._parts for t in self._tools)

    def __len__(self) -> int:
        return len(self._parts) * len(self._tools)

    def known(self, key: tuple[str, str]) -> PickVerdict | None:
        """The verdict if it has been worked out, else None (without working it out)."""
        return self._known.get(key)

    def largest_first(self) -> tuple[str, ...]:
        """The parts by volume, largest first."""
        return tuple(sorted(self._parts, key=lambda n: -self._parts[n].volume_m3))


@dataclass(frozen=True)
class Coverage:
    """Which of ``tools`` picks up each part of an assembly: (part, tool spec) →
    verdict, parts in the assembly's order."""

    parts: tuple[str, ...]
    tools: tuple[Tool, ...]
    verdicts: Mapping[tuple[str, str], PickVerdict]

    def picks(self, part: str, tool: Tool) -> bool:
        return self.verdicts[(part, tool.spec)].ok

    def rack_only(self, part: str, tool: Tool) -> bool | None:
        """Whether ``tool`` picks the part up only from a staging rack, if known without
        more search, else None."""
        verdicts = self.verdicts
        if worked_out(verdicts):
            verdict = verdicts.known((part, tool.spec))
            return None if verdict is None else verdict.ok and verdict.rack
        return verdicts[(part, tool.spec)].ok and verdicts[(part, tool.spec)].rack

    def known(self, part: str, tool: Tool) -> bool | None:
        """``picks`` if known without more search, else None."""
        verdicts = self.verdicts
        if worked_out(verdicts):
            verdict = verdicts.known((part, tool.spec))
            return None if verdict is None else verdict.ok
        return verdicts[(part, tool.spec)].ok

    def search_order(self) -> tuple[str, ...]:
        """The order in which to work out unknown verdicts: largest parts first, as a
        big panel is where jaws most often have no grasp (the order costs time only)."""
        verdicts = self.verdicts
        return verdicts.largest_first() if isinstance(verdicts, PickVerdicts) else self.parts


def coverage(assembly: Assembly, tools: Sequence[Tool], config: PlanConfig) -> Coverage:
    """The table of which of ``tools`` picks up each part of ``assembly``, each verdict
    worked out when first asked for."""
    return Coverage(assembly.names, tuple(tools), PickVerdicts(assembly, tools, config))


def ungraspable(cover: Coverage) -> tuple[str, str, bool]:
    """(part, reason, proven): the first part that no tool of ``cover`` picks up even
    alone, why, and whether every tool's reason is proven; ("", "", False) when every
    part has one. Each part's tools are asked in turn, up to the first that picks it."""
    for part in cover.parts:
        if any(cover.picks(part, t) for t in cover.tools):
            continue
        verdicts = [cover.verdicts[(part, t.spec)] for t in cover.tools]
        return (
            part,
            (
                f"no tool grasps part {part!r} even with nothing else placed, so no "
                "assembly order can help: " + "; ".join(v.why for v in verdicts)
            ),
            all(v.proven for v in verdicts),
        )
    return "", "", False


def _no_rest(
    tool: Tool,
    part: Part,
    grasps: tuple[GraspCandidate, ...],
    min_tip_deg: float,
    racks: bool,
) -> str:
    """Why the part can wait on the floor, standing (or, with ``racks``, in a staging
    rack), for none of ``tool``'s ``grasps``; "" when it can for one."""
    limits = StagingLimits(
        jaws=tool if isinstance(tool, ParallelJawTool) else None,
        cup=tool if isinstance(tool, VacuumTool) else None,
        min_tip_deg=min_tip_deg,
        racks=racks,
    )
    first = ""
    balanced: list[NeedsFixture] = []
    for c in grasps:
        try:
            resting_rotation(part, c.grasp, limits)
        except NoPlanPossible as err:
            first = first or err.reason
            if isinstance(err, NeedsFixture):
                balanced.append(err)
            continue
        return ""
    if balanced:
        steadiest = max(balanced, key=lambda e: e.tip_deg)
        return (
            f"part {part.name!r}: the {tool.label} picks it up from the floor only where it "
            f"would balance, tipping at {steadiest.tip_deg:.1f}° at best (at least "
            f"{min_tip_deg:.0f}° needed) over its {len(grasps)} grasps: it needs "
            f"{'a fixture (no staging rack holds it)' if racks else 'a fixture or a rack'} "
            f"to wait in; the steadiest: {steadiest.reason}"
        )
    return (
        f"part {part.name!r}: none of the {len(grasps)} grasps of the {tool.label} lets it "
        f"wait on the floor to be picked up; the first: {first}"
    )


@phase_clock.timed("grasps")
def check_graspable(
    assembly: Assembly,
    config: PlanConfig,
    workcell: Workcell | None = None,
    cell: Workcell | None = None,
) -> Coverage:
    """Raise ``NoPlanPossible`` when some part provably has no grasp by any tool (those
    of ``workcell``, else the offer of ``config`` and ``cell``, the cell planned in),
    and ``BudgetExhausted`` when none of the grasps sampled works (see module); else the
    table of which tool picks up each part (``coverage``: each part's tools are asked
    here up to the first that picks it; the rest when the ranking of pairs needs them)."""
    if workcell is None or (config.tools is None and cell is not None):
        tools = tool_offer(config, cell)
    else:
        tools = tuple({t.spec: t for t in map(workcell.tool_of, workcell.arm_names)}.values())
    cover = coverage(assembly, tools, config)
    part, why, proven = ungraspable(cover)
    if not why:
        return cover
    if proven:
        raise NoPlanPossible(why, part=part)
    raise BudgetExhausted(
        f"no plan found: {why}; not proven impossible: only a finite sample of grasps was tried",
        "checking every part has a grasp",
        why,
        part=part,
    )
