"""``plan_disassembly``: the order parts leave the assembly and the path each takes.

Strategy "paper" is the paper's disassembly planner, faithfully: IDDFS with
initial and maximum depth = number of parts, the paper's contact rule, and
for every candidate removal an RRT-Connect (translation only) to the Alg. 2
goal among the remaining parts, nothing cached between nodes. Two additions,
both because the two arms build the assembly up from the floor (the paper's own
orders satisfy them): the floor rule — the first part placed (last removed)
rests on the floor — and no part passes below the floor.

Strategy "default" gives the same guarantees faster and with more motions:
memoised search over sets of remaining parts, blocker sets per part and
direction (straight lines, slides along contact planes), SE(3) RRT-Connect as
the last resort, the "connected" (or paper) contact rule and the floor rule
(the first part placed rests on the floor).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from furniplan import phase_clock
from furniplan.config import ORIENTATIONS, STRATEGIES, PlanConfig, Tolerances
from furniplan.deadline import Termination
from furniplan.errors import BudgetExhausted, ConfigError, NoPlanPossible, PlanningTimeout
from furniplan.geometry.assembly import Assembly
from furniplan.sequence.blocking import MoveLibrary
from furniplan.sequence.caught import Catch
from furniplan.sequence.enclosure import Enclosure
from furniplan.sequence.memo import PosedMemo, SequenceMemo
from furniplan.sequence.orientation import pose_name, resting_poses
from furniplan.sequence.plan import DisassemblyPlan, RemovalPath, SequenceStats
from furniplan.sequence.problems import DefaultProblem, PaperProblem
from furniplan.sequence.removal_rrt import RRTRemover, motion_resolution_m
from furniplan.sequence.rules import check_rule, components
from furniplan.sequence.search import Forbidden, SearchResult, iddfs, memo_search
from furniplan.sequence.world import Contacts, World

_DEFAULT_CONFIG = PlanConfig()


def _check_config(config: PlanConfig) -> None:
    if config.strategy not in STRATEGIES:
        raise ConfigError(
            f"unknown strategy {config.strategy!r}; valid strategies are: {', '.join(STRATEGIES)}"
        )
    if config.orientation not in ORIENTATIONS:
        raise ConfigError(
            f"unknown orientation {config.orientation!r}; "
            f"valid orientations are: {', '.join(ORIENTATIONS)}"
        )
    check_rule(config.contact_rule)


def _default_contacts(assembly: Assembly, tolerances: Tolerances):
    from furniplan.geometry.contacts import analyse_contacts

    return analyse_contacts(assembly, tolerances)


def _default_world(assembly: Assembly, tolerances: Tolerances) -> World:
    from furniplan.geometry.collision import CollisionWorld

    return CollisionWorld(assembly, tolerances)


def _enclosure(posed: _Posed) -> Enclosure:
    world = posed.world
    # Which pairs overlap in the model only a CollisionWorld knows; without it, no proof.
    overlaps = getattr(world, "model_overlaps", None)
    memo = None if posed.memo is None else posed.memo.cavities
    return Enclosure(posed.assembly, posed.config.tolerances.collision_m, overlaps, memo)


def on_floor_test(assembly: Assembly, tolerances: Tolerances) -> Callable[[str], bool]:
    """Whether a part rests on the floor: its lowest point within the contact tolerance of 0."""

    def test(name: str) -> bool:
        p = assembly.part(name)
        tol = max(tolerances.contact_m, tolerances.contact_relative * p.thickness_m)
        return bool(p.bounds[0, 2] <= tol)

    return test


@dataclass(frozen=True)
class Exclusions:
    """What a disassembly must not be: another answer than those the arms failed in.

    forbidden: pairs (state, part) — never remove ``part`` from the set of parts
        ``state``; the two-arm planner passes the placements it could not make, to
        get another order (the paper's loop).
    skip_poses: ``T_world_assembly`` (4, 4) of resting poses not to plan in (with
        ``orientation="auto"``: those the arms already failed in).
    """

    forbidden: Forbidden = frozenset()
    skip_poses: tuple[NDArray[np.float64], ...] = ()


@phase_clock.timed("sequence")
def plan_disassembly(
    assembly: Assembly,
    config: PlanConfig = _DEFAULT_CONFIG,
    *,
    contacts=None,
    exclude: Exclusions = Exclusions(),  # noqa: B008 (frozen)
    termination: Termination | None = None,
    memo: SequenceMemo | None = None,
) -> DisassemblyPlan:
    """Plan the disassembly of ``assembly``; read backwards it is the assembly order.

    contacts: a ``ContactGraph`` of ``assembly`` to reuse (built here when omitted);
        a ``CollisionWorld`` to reuse is given as ``memo``'s ``world``. With
        ``orientation="auto"`` they serve the as-is pose only; rotated poses get
        their own.
    exclude: the orders and poses not to return.
    termination: when to stop (default: ``config.timeout_s`` from now, or the
        command's deadline if sooner).
    memo: what earlier calls for this same ``assembly`` object found that no
        exclusion changes (``memo.py``), kept there for the next (None: nothing
        kept, and the collision world built). The plan is the one a call without it
        returns; only its work, and so its stats, are less.
    Raises ``NoPlanPossible`` (with the deepest state reached and why each of
    its parts cannot leave) when the search is exhausted and every removal it
    cut was proven impossible, ``BudgetExhausted`` when some was cut only by
    the sampling budget (in any resting pose tried), ``PlanningTimeout`` after
    ``config.timeout_s``, ``ConfigError`` for unknown options.
    """
    _check_config(config)
    if termination is None:
        termination = Termination.within(config.timeout_s)
    forbidden, skip_poses = exclude.forbidden, exclude.skip_poses
    if memo is not None:
        memo.serve(assembly)
    if config.orientation == "as-is":
        posed = _posed(assembly, config, contacts, np.eye(4), memo)
        return _plan_pose(posed, termination, {}, forbidden, memo)
    t_orient = time.perf_counter()
    poses = resting_poses(assembly) if memo is None else memo.resting_poses()
    extra = {"orientation": time.perf_counter() - t_orient}
    failures: list[tuple[NDArray[np.float64], NoPlanPossible | BudgetExhausted]] = []
    poses = [T for T in poses if not any(np.allclose(T, S, atol=1e-9) for S in skip_poses)]
    if not poses:
        raise NoPlanPossible("no other resting pose to plan in")
    for T in poses:
        try:
            posed = _posed(assembly, config, contacts, T, memo)
            return _plan_pose(posed, termination, extra, forbidden, memo)
        except (NoPlanPossible, BudgetExhausted) as err:
            failures.append((T, err))
    cut = [(T, e) for T, e in failures if isinstance(e, BudgetExhausted)]
    if cut:
        raise _budget_in_poses(
            failures, cut, f"{len(poses)} resting poses{' left' if skip_poses else ''}"
        )
    first = failures[0][1]
    assert isinstance(first, NoPlanPossible)
    which = "resting poses left; the first" if skip_poses else "resting poses; as-is"
    raise NoPlanPossible(f"no plan in any of {len(poses)} {which}: {first.reason}", first.details)


def _budget_in_poses(
    failures: list[tuple[NDArray[np.float64], NoPlanPossible | BudgetExhausted]],
    cut: list[tuple[NDArray[np.float64], BudgetExhausted]],
    which: str,
) -> BudgetExhausted:
    """Some resting pose ended by a sampling budget: not proven, whatever the others proved."""
    proven = [f"{pose_name(T)}: {e.reason}" for T, e in failures if isinstance(e, NoPlanPossible)]
    tried = "; ".join(f"{pose_name(T)}: {e.tried}" for T, e in cut)
    if all(e.held for _, e in cut):
        some = "each" if len(cut) == len(failures) else str(len(cut))
        head = (
            f"no plan in any of {which}, and more time will not find one: in {some} of them "
            "the parts left interlock"
        )
    else:
        held = sum(1 for _, e in cut if e.held)
        head = (
            f"no plan in any of {which}, not proven impossible: in {len(cut)} of them the "
            "sampling budget cut some removal"
            + (f" (in {held} of them the parts left interlock)" if held else "")
        )
    text = f"{head}; first, {pose_name(cut[0][0])}: {cut[0][1]}"
    if proven:
        text += "\nproven in the other poses: " + "; ".join(proven)
    err = BudgetExhausted(text, "planning the sequence", tried)
    err.held = cut[0][1].held if all(e.held for _, e in cut) else ""
    return err


@dataclass(frozen=True)
class _Posed:
    """The sequence problem in one resting pose: the assembly turned by
    ``T_world_assembly``, the options, its contact graph and collision world when
    known (None: built for it), and what earlier calls kept for the pose (None:
    nothing)."""

    assembly: Assembly
    config: PlanConfig
    contacts: Contacts | None
    world: World | None
    T_world_assembly: NDArray[np.float64]
    memo: PosedMemo | None = None


def _posed(
    assembly: Assembly,
    config: PlanConfig,
    contacts: Contacts | None,
    T: NDArray[np.float64],
    memo: SequenceMemo | None,
) -> _Posed:
    """The problem in the pose ``T`` of ``assembly`` (as given): what ``memo`` kept for
    it, else the assembly turned, with ``contacts`` and the memo's given world when the
    turn is none."""
    kept = None if memo is None else memo.posed(T, config)
    if kept is not None:
        return _Posed(kept.assembly, config, kept.contacts, kept.world, T, kept)
    turned = assembly.transformed(T)
    if turned is not assembly:  # the identity: what was given serves as it is
        return _Posed(turned, config, None, None, T)
    return _Posed(turned, config, contacts, None if memo is None else memo.world, T)


def _plan_pose(
    posed: _Posed,
    termination: Termination,
    extra_times: dict[str, float],
    forbidden: Forbidden,
    memo: SequenceMemo | None = None,
) -> DisassemblyPlan:
    assembly, config = posed.assembly, posed.config
    tol = config.tolerances
    times = dict(extra_times)
    t = time.perf_counter()
    contacts = posed.contacts
    if contacts is None:
        contacts = _default_contacts(assembly, tol)
    times["contacts"] = time.perf_counter() - t
    t = time.perf_counter()
    world = posed.world
    if world is None:
        world = _default_world(assembly, tol)
    times["collision_world"] = time.perf_counter() - t
    checks0 = world.checks
    left = termination.left_s()
    if left <= 0.0:
        raise termination.timeout()
    kept = posed.memo
    if memo is not None and kept is None:
        kept = memo.keep(posed.T_world_assembly, config, PosedMemo(assembly, contacts, world))
    built = replace(posed, contacts=contacts, world=world, memo=kept)

    t_search = time.perf_counter()
    try:
        result, rule, rrt_calls = _search(built, termination.at_s, left, forbidden, times)
    except BudgetExhausted:
        raise  # counted in checks, not seconds: its message stands
    except PlanningTimeout as e:
        # The search's own message counts from its start; say the user's limit.
        raise termination.timeout(e.tried) from None
    times["search"] = time.perf_counter() - t_search
    stats = SequenceStats(
        nodes_expanded=result.nodes,
        collision_checks=world.checks - checks0,
        rrt_calls=rrt_calls,
        time_s=times,
    )
    return _as_plan(built, result, rule, stats)


def _search(
    posed: _Posed, deadline: float, left: float, forbidden: Forbidden, times: dict[str, float]
) -> tuple[SearchResult, str, int]:
    """The strategy's search within ``left`` seconds (its contacts and world built): its
    result, the contact rule it kept and its RRT calls (the time of its RRTs, lines and
    slides in ``times``)."""
    assembly, config, contacts, world = posed.assembly, posed.config, posed.contacts, posed.world
    assert contacts is not None and world is not None
    tol = config.tolerances
    rrt_calls = 0
    if config.strategy == "paper":
        problem = PaperProblem(
            assembly,
            world,
            contacts,
            resolution_m=motion_resolution_m(assembly, tol),
            time_s=config.rrt_time_s,
            seed=config.seed,
            on_floor=on_floor_test(assembly, tol),
            deadline=deadline,
            enclosure=_enclosure(posed),
        )
        result = iddfs(problem, left, forbidden)
        rrt_calls, times["rrt"] = problem.rrt_calls, problem.rrt_time_s
        rule = "paper"
    else:
        rule = config.contact_rule
        if rule == "connected":
            pieces = components(frozenset(assembly.names), contacts)
            if len(pieces) > 1:
                raise NoPlanPossible(
                    "the assembly is not one connected piece, so no order keeps every "
                    "stage connected (try contact rule 'paper')",
                    tuple(f"piece {i + 1}: {', '.join(sorted(p))}" for i, p in enumerate(pieces)),
                )
        kept = posed.memo
        library = MoveLibrary(assembly, world, contacts, tol, None if kept is None else kept.moves)
        rrt = RRTRemover(
            assembly,
            world,
            tol,
            time_s=config.rrt_time_s,
            seed=config.seed,
            margin_m=library.margin_m,
            deadline=deadline,
            memo=None if kept is None else kept.rrt,
        )
        problem_d = DefaultProblem(
            assembly.names,
            library,
            contacts,
            rule,
            on_floor=on_floor_test(assembly, tol),
            centroids={p.name: p.centroid for p in assembly.parts},
            volumes={p.name: p.volume_m3 for p in assembly.parts},
            rrt=rrt,
            enclosure=_enclosure(posed),
            catch=Catch(assembly, world, _overlap_depths(assembly, contacts)),
        )
        result = memo_search(problem_d, left, forbidden)
        rrt_calls, times["rrt"] = rrt.calls, rrt.time_spent_s
        times["lines"], times["slides"] = library.lines_time_s, library.slides_time_s
    return result, rule, rrt_calls


def _overlap_depths(assembly: Assembly, contacts: Contacts) -> dict[frozenset[str], float]:
    """How deep each pair of parts overlaps in the model (pairs that do), metres."""
    out = {}
    for a in assembly.names:
        for b in contacts.neighbours(a):
            depth = float(getattr(contacts.contact(a, b), "overlap_m", 0.0))
            if depth > 0.0:
                out[frozenset((a, b))] = depth
    return out


def _as_plan(
    posed: _Posed, result: SearchResult, rule: str, stats: SequenceStats
) -> DisassemblyPlan:
    present = set(posed.assembly.names)
    paths = []
    for name, move in result.steps:
        present.discard(name)
        paths.append(
            RemovalPath(
                part=name,
                poses=move.poses,
                kind=move.kind,
                direction=move.direction,
                obstacles=tuple(sorted(present)),
            )
        )
    return DisassemblyPlan(
        removal_order=tuple(n for n, _ in result.steps),
        paths=tuple(paths),
        strategy=posed.config.strategy,
        contact_rule=rule,
        T_world_assembly=np.asarray(posed.T_world_assembly, dtype=float),
        stats=stats,
    )
