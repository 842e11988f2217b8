"""``Catch``: whether a part's neighbours hold it so closely that no small motion starts it.

A sampled removal path (RRT-Connect) that is not found proves nothing, so a search
ending there reads "not proven impossible", as if more time might help. When every
one of a spread of small rigid motions of a part — translations along its candidate
directions and a sphere of others, and turns about axes through its centre and the
corners of its bounds — runs into a neighbour before any point of it has moved
``reach_m``, the part cannot start to move alone, whatever the budget. That is
evidence, not proof (a free motion may lie between the samples, or need another part
to move with it), and it is reported as such. The floor counts as one of the
neighbours: a part resting on it may be held by it as much as by the parts beside it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.poses import transform_points
from furniplan.sequence.world import World

_SPHERE = 96  # translations besides the candidate directions
_SIGNS = (1.0, -1.0)
# Where along each probe it is checked, its end first (where a held part is stopped):
# quarters of ``reach_m``, so nothing thicker than that is passed through.
_STAGES = (1.0, 0.25, 0.5, 0.75)
REACH_M = 0.005
"""How far a point of a caught part gets in any probe: 5 mm, beyond the play of a dowel
or a groove (``Tolerances.placement_m``, 2 mm) and fifty times the depth a moving part
may sink into another (``collision_m``), so neither frees a part by itself."""


def sphere(n: int) -> NDArray[np.float64]:
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = np.pi * (1.0 + 5.0**0.5) * i
    return np.c_[np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]


class Catch:
    """Which parts no small motion frees among which others, each answer kept.

    overlaps: depth (m) of each pair's overlap in the model, by the pair, for the report.
    reach_m: how far the farthest point of the part moves in each probe.
    """

    def __init__(
        self,
        assembly: Assembly,
        world: World,
        overlaps: Mapping[frozenset[str], float] | None = None,
        reach_m: float = REACH_M,
    ) -> None:
        self.assembly = assembly
        self.world = world
        self.overlaps = dict(overlaps or {})
        self.reach_m = reach_m
        self._probes: dict[str, list[list[NDArray[np.float64]]]] = {}
        self._known: dict[tuple[str, frozenset[str]], int | None] = {}

    def caught(
        self,
        name: str,
        obstacles: frozenset[str],
        directions: Iterable[NDArray[np.float64]] = (),
    ) -> int | None:
        """The number of small motions of ``name`` tried, each blocked by ``obstacles``;
        None when one is free. ``directions``: (3,) unit vectors to try first (the part's
        candidate directions, where grooves and dowels point). Going below the floor
        blocks a probe too."""
        key = (name, obstacles)
        if key not in self._known:
            probes = self._probes_of(name, directions)
            others = sorted(obstacles - {name})
            for poses in probes:
                if deadline.passed():
                    return None  # no claim past the command's deadline, and none kept
                if not self._blocked(name, poses, others):
                    self._known[key] = None
                    return None
            self._known[key] = len(probes)
        return self._known[key]

    def interlock(
        self, state: frozenset[str], directions: Mapping[str, list[NDArray[np.float64]]]
    ) -> str | None:
        """Why no part of ``state`` can start to move alone (each caught by the others), or
        None when one can. ``directions``: each part's candidate directions; the parts
        are probed in their order (those likeliest free first: a part's probes all run
        when it is caught)."""
        counts = []
        for name in directions if set(directions) == state else sorted(state):
            n = self.caught(name, state - {name}, directions.get(name, []))
            if n is None:
                return None
            counts.append(n)
        text = (
            f"none of them can start to move alone: every one of the {min(counts)} to "
            f"{max(counts)} small motions tried of each (translations and turns) runs into "
            f"another part or the floor before any point of it moves "
            f"{self.reach_m * 1e3:g} mm, so no removal of a single part exists, however "
            "long the search runs (sampled, not proven)"
        )
        deep = sorted(
            ((d, sorted(pair)) for pair, d in self.overlaps.items() if pair <= state),
            reverse=True,
        )
        if deep:
            pairs = ", ".join(f"{a} and {b} by {d * 1e3:.1f} mm" for d, (a, b) in deep)
            text += (
                f"; among them the model has parts overlapping ({pairs}), each honoured "
                "as a joint that comes apart only along a way it allows: if an overlap is "
                "a modelling error rather than a dowel, tenon or groove, fix the model"
            )
        return text

    def _blocked(self, name: str, poses: list[NDArray[np.float64]], others: list[str]) -> bool:
        return any(
            self.world.below_floor(name, T) or self.world.penetrates(name, T, others) for T in poses
        )

    def _probes_of(
        self, name: str, directions: Iterable[NDArray[np.float64]]
    ) -> list[list[NDArray[np.float64]]]:
        """Each probe's poses of ``name`` at ``_STAGES`` of its way."""
        if name not in self._probes:
            part = self.assembly.part(name)
            T0 = np.asarray(part.T_world_part, dtype=float)
            probes = []
            for d in [*directions, *sphere(_SPHERE)]:
                step = self.reach_m * np.asarray(d, dtype=float)
                probes.append([_shifted(T0, s * step) for s in _STAGES])
            verts = transform_points(T0, np.asarray(part.mesh.convex_hull.vertices))
            for pivot, rotvec in _turns(verts, part.axes, self.reach_m):
                probes.append([_turned(T0, pivot, s * rotvec) @ T0 for s in _STAGES])
            self._probes[name] = probes
        return self._probes[name]


def _shifted(T: NDArray[np.float64], offset: NDArray[np.float64]) -> NDArray[np.float64]:
    out = T.copy()
    out[:3, 3] += offset
    return out


def _turned(
    T: NDArray[np.float64], pivot: NDArray[np.float64], rotvec: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The world-frame turn by ``rotvec`` (3,) about an axis through ``pivot`` (3,)."""
    M = np.eye(4)
    M[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    M[:3, 3] = pivot - M[:3, :3] @ pivot
    return M


def _turns(
    verts: NDArray[np.float64], part_axes: NDArray[np.float64], reach_m: float
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """(pivot (3,), rotation vector (3,)) of turns whose farthest point of ``verts`` (k, 3)
    moves ``reach_m``: about the world's and the part's axes, through the centre and each
    corner of the vertices' bounds, both ways."""
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    corners = np.array([[(lo, hi)[(i >> k) & 1][k] for k in range(3)] for i in range(8)])
    pivots = np.vstack([(lo + hi) / 2.0, corners])
    axes = [np.eye(3)[k] for k in range(3)] + [np.asarray(a, dtype=float) for a in part_axes]
    unique: list[NDArray[np.float64]] = []
    for a in axes:
        a = a / np.linalg.norm(a)
        if all(abs(float(a @ u)) < 1.0 - 1e-6 for u in unique):
            unique.append(a)
    out = []
    for u in unique:
        for p in pivots:
            off = verts - p
            radius = float(np.linalg.norm(off - np.outer(off @ u, u), axis=1).max())
            if radius <= 0.0:
                continue
            out += [(p, sign * u * (reach_m / radius)) for sign in _SIGNS]
    return out
