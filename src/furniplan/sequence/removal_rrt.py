"""Sampled removal paths: RRT-Connect for one part among the parts still present.

``paper_removal`` is the paper's check (Alg. 1): translation only, from the
final pose to the Alg. 2 goal (raised, if needed, so the part's lowest point is
not below the floor). ``RRTRemover`` is the default planner's last
resort: rotation allowed (SE(3)), to a pose clear of the assembly's bounds,
with results kept: a path free among S is free among any subset of S, and a
failure among S is taken to hold for every superset of S (more obstacles never
open a way out).

Both keep parts above the floor (the paper does not say; a part passing under
the floor is not a removal a robot can make) and verify every path with the
collision world's finer ``path_free`` before accepting it.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from furniplan.config import Tolerances
from furniplan.errors import PlanningTimeout
from furniplan.geometry.assembly import Assembly
from furniplan.sequence.goals import assembly_direction, assembly_goal, clearing_distance
from furniplan.sequence.moves import Move
from furniplan.sequence.rrt import RRTResult, rrt_connect, seed_for
from furniplan.sequence.world import World


def motion_resolution_m(assembly: Assembly, tolerances: Tolerances) -> float:
    """Largest motion between two checks: a fraction of the thinnest part (DESIGN)."""
    return tolerances.motion_step_fraction * min(p.thickness_m for p in assembly.parts)


def part_radius_m(assembly: Assembly, name: str) -> float:
    """Distance of the part's farthest vertex from its origin (its centroid), metres."""
    return float(np.linalg.norm(assembly.part(name).mesh.vertices, axis=1).max())


def workspace(
    assembly: Assembly, name: str, goal_position: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(2, 3) box for the part's origin: the assembly and the goal, padded by the part's size."""
    pad = part_radius_m(assembly, name) + 0.25 * assembly.largest_dimension_m
    b = assembly.bounds
    lo = np.minimum(b[0], goal_position) - pad
    hi = np.maximum(b[1], goal_position) + pad
    lo[2] = 0.0  # a part's centroid below the floor means the part is below it
    return np.array([lo, hi])


def _validity(world: World, name: str, obstacles: tuple[str, ...]):
    def ok(T: NDArray[np.float64]) -> bool:
        return not world.below_floor(name, T) and not world.penetrates(name, T, obstacles)

    return ok


def _as_move(name: str, res: RRTResult, label: str, blockers: frozenset[str]) -> Move:
    assert res.poses is not None
    chord = res.poses[-1, :3, 3] - res.poses[0, :3, 3]
    direction = chord / max(float(np.linalg.norm(chord)), 1e-12)
    return Move(name, "rrt", label, direction, res.poses, blockers)


def paper_removal(
    assembly: Assembly,
    world: World,
    name: str,
    obstacles: frozenset[str],
    *,
    resolution_m: float,
    time_s: float,
    seed: int,
) -> tuple[Move | None, str, RRTResult]:
    """Alg. 1: RRT-Connect over the part's position to its Alg. 2 goal.

    Returns (move or None, a sentence on the outcome, the raw result).
    """
    part = assembly.part(name)
    goal = assembly_goal(assembly, name)
    # The part's lowest point must not end below the floor either.
    goal[2] = max(goal[2], -float(part.mesh.bounds[0, 2]))
    T_goal = part.T_world_part.copy()
    T_goal[:3, 3] = goal
    obs = tuple(sorted(obstacles))
    where = "(" + ", ".join(f"{v:.3f}" for v in goal) + ") m"
    hit = world.colliding_with(name, T_goal, obs)
    if hit:
        # RRT-Connect would wait out its whole time for a free goal sample; say so at once.
        msg = f"the Alg. 2 goal {where} collides with {', '.join(hit)}"
        return None, msg, RRTResult(None, "Invalid goal", 0.0, 0)
    res = rrt_connect(
        _validity(world, name, obs),
        part.T_world_part,
        T_goal,
        workspace(assembly, name, goal),
        space="R3",
        resolution_m=resolution_m,
        time_s=time_s,
        seed=seed_for(seed, "paper", name, *obs),
    )
    if res.poses is not None and world.path_free(name, res.poses, obs, floor=True) is None:
        names = frozenset(assembly.names) - obstacles - {name}
        return _as_move(name, res, "RRT-Connect to the Alg. 2 goal", names), "", res
    if res.poses is not None:
        return None, f"the RRT path to the Alg. 2 goal {where} failed the fine collision check", res
    return (
        None,
        (
            f"RRT-Connect found no path to the Alg. 2 goal {where} in {time_s:g} s "
            f"({res.status.lower()})"
        ),
        res,
    )


class RRTRemover:
    """SE(3) RRT-Connect removals with monotone reuse of successes and failures."""

    def __init__(
        self,
        assembly: Assembly,
        world: World,
        tolerances: Tolerances,
        *,
        time_s: float,
        seed: int,
        margin_m: float,
        deadline: float | None = None,
    ) -> None:
        self.assembly = assembly
        self.world = world
        self.time_s = time_s
        self.seed = seed
        self.margin_m = margin_m
        self.deadline = deadline
        self.resolution_m = motion_resolution_m(assembly, tolerances)
        self.calls = 0
        self.time_spent_s = 0.0
        self._failed: dict[str, list[frozenset[str]]] = {n: [] for n in assembly.names}
        self._why: dict[tuple[str, frozenset[str]], str] = {}

    def goal(self, name: str) -> NDArray[np.float64]:
        """(4, 4) the part at its final orientation, translated clear of the assembly.

        Along the Alg. 2 direction with z mirrored up; clear of the bounds, so
        free of every part.
        """
        part = self.assembly.part(name)
        verts = np.asarray(part.mesh.vertices) + part.centroid
        for d in (assembly_direction(self.assembly, name), np.array([0.0, 0.0, 1.0])):
            d = d.copy()
            d[2] = abs(d[2])
            d /= np.linalg.norm(d)
            T = part.T_world_part.copy()
            T[:3, 3] += d * clearing_distance(verts, self.assembly.bounds, d, self.margin_m)
            if not self.world.below_floor(name, T):
                return T
        return T

    def known_to_fail(self, name: str, obstacles: frozenset[str]) -> bool:
        return any(f <= obstacles for f in self._failed[name])

    def why(self, name: str, obstacles: frozenset[str]) -> str:
        """Why no sampled path of ``name`` among ``obstacles`` is known."""
        for (n, f), text in self._why.items():
            if n == name and f <= obstacles:
                return text
        return "RRT-Connect was not tried"

    def attempt(self, name: str, obstacles: frozenset[str]) -> Move | None:
        """A sampled path of ``name`` out of the assembly among ``obstacles``, or None."""
        if self.known_to_fail(name, obstacles):
            return None
        budget = self.time_s
        if self.deadline is not None:
            left = self.deadline - time.monotonic()
            if left <= 0.0:
                raise PlanningTimeout("time limit reached during an RRT-Connect query")
            budget = min(budget, left)
        part = self.assembly.part(name)
        T_goal = self.goal(name)
        obs = tuple(sorted(obstacles))
        self.calls += 1
        res = rrt_connect(
            _validity(self.world, name, obs),
            part.T_world_part,
            T_goal,
            workspace(self.assembly, name, T_goal[:3, 3]),
            space="SE3",
            resolution_m=self.resolution_m,
            radius_m=part_radius_m(self.assembly, name),
            time_s=budget,
            seed=seed_for(self.seed, "se3", name, *obs),
        )
        self.time_spent_s += res.time_s
        if res.poses is not None and self.world.path_free(name, res.poses, obs, floor=True) is None:
            blockers = frozenset(self.assembly.names) - obstacles - {name}
            return _as_move(name, res, "RRT-Connect in SE(3)", blockers)
        if budget >= self.time_s:  # a truncated query proves nothing
            self._failed[name].append(obstacles)
        detail = "its path failed the fine collision check" if res.poses is not None else res.status
        self._why[(name, obstacles)] = (
            f"RRT-Connect in SE(3) found no path among {len(obs)} parts "
            f"in {budget:g} s ({detail.lower()})"
        )
        return None
