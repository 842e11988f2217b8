"""What is where at one moment of the assembly: placed parts, staged parts, the
other arm and the part an arm carries; and the validity test of one arm's
configuration in that scene.

The moving arm and its tool are checked against everything: the floor, its
own links, placed and staged parts, the other arm (links, tool, base and
pedestal). A carried part is checked against the other arm (moving links and
fixed base/pedestal) and both arms' bases and pedestals, and, when
``carried_free`` is set (carrying, not inserting), against the floor and the
placed and staged parts. While inserting, the part's own motion relative to
the other parts was proven free by the disassembly planner.

A scene checks configurations in batches (``first_invalid``) with the fast
layer of ``batched_scene.py``, or, with ``validity="exact"``, pair by pair on
the real shapes; both give the same verdicts (tests/motion/test_batched_validity.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.config import Validity
from furniplan.geometry.coal_mesh import transform3s
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.mesh_poses import MeshPose
from furniplan.two_arm.batched_scene import BatchedCheck
from furniplan.two_arm.part_shapes import Carried, PartShape


@dataclass(eq=False)
class Counters:
    """Work done by validity tests (shared by all scenes of one plan)."""

    checks: int = 0
    by_phase: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Held:
    """The part the moving arm's tool holds in a scene.

    part: its name. T_tcp_part: (4, 4) float, its pose in the TCP frame.
    free: also test it against the floor and the parts (carried, not inserted:
        while inserting, its motion among the parts was proven free by the
        disassembly planner).
    """

    part: str
    T_tcp_part: NDArray[np.float64]
    free: bool = False


@dataclass(frozen=True, eq=False)
class Layout:
    """What is where around the moving arm at one moment.

    q_other: (6,) float, the other arm, still (None: left out, for re-checking a
        motion against parts only).
    parts: the parts present (placed and staged), part name → T_world_part (4, 4).
    touching: parts the moving arm's tool may touch (the part it is about to grip
        or has just released): its tool is not tested against them.
    held: the part the tool holds, if any.
    """

    q_other: NDArray[np.float64] | None
    parts: Mapping[str, NDArray[np.float64]]
    touching: tuple[str, ...] = ()
    held: Held | None = None


@dataclass(frozen=True, eq=False)
class CheckSettings:
    """How a scene checks: ``phase`` names its checks in the ``counters``; the floor
    at ``floor_z``; every clearance grown by ``margin_m``; ``validity`` the mode."""

    counters: Counters
    phase: str = ""
    floor_z: float = 0.0
    margin_m: float = 0.0
    validity: Validity = "fast"


class ArmScene:
    """The validity test of one arm's configurations in a frozen scene.

    arm: the moving arm's collision model; other: the other arm's (None: not
    checked). shapes: every part's collision data; layout: what is where;
    settings: how it checks.
    """

    def __init__(
        self,
        arm: ArmCollisionModel,
        other: ArmCollisionModel | None,
        shapes: Mapping[str, PartShape],
        layout: Layout,
        settings: CheckSettings,
    ) -> None:
        q_other = layout.q_other
        held = layout.held
        self.arm = arm
        self.other = other
        self.q_other = None if q_other is None else np.asarray(q_other, dtype=float)
        self.carried = None if held is None else Carried(shapes[held.part], held.T_tcp_part)
        self.carried_free = held is not None and held.free
        self.floor_z = settings.floor_z
        self.counters = settings.counters
        self.phase = settings.phase
        self.shapes = shapes
        self.part_poses = {n: np.asarray(T, dtype=float) for n, T in layout.parts.items()}
        self.touching = tuple(layout.touching)
        self._req = coal.CollisionRequest()
        self._req.security_margin = settings.margin_m
        self.margin_m = settings.margin_m
        self._req.enable_contact = False
        self._res = coal.CollisionResult()
        self._flange = arm.flange_shape
        if self.carried is not None:
            self.T_flange_part = arm.kinematics.T_flange_tcp @ self.carried.T_tcp_part
            T_link_shape = arm.shapes[self._flange].T_link_shape
            self._T_flange_shape_part = np.linalg.inv(T_link_shape) @ self.T_flange_part
        self.validity = settings.validity
        self._batched = BatchedCheck(self) if settings.validity == "fast" else None

    @cached_property
    def _mesh_names(self) -> list[str]:
        return [n for n in self.part_poses if n not in self.touching]

    @cached_property
    def _meshes(self) -> list[MeshPose]:
        return [(self.shapes[n].model, self.part_poses[n]) for n in self._mesh_names]

    @cached_property
    def _touch(self) -> list[MeshPose]:
        return [(self.shapes[n].model, T) for n, T in self.part_poses.items() if n in self.touching]

    @cached_property
    def _fixed(self) -> list[tuple[coal.CollisionGeometry, coal.Transform3s]]:
        """Obstacles of the carried part: both arms' bases and pedestals."""
        other = self.other
        fixed = self.arm.fixed_obstacles() + (other.fixed_obstacles() if other else [])
        return [(geom, transform3s(T)) for geom, T in fixed]

    @cached_property
    def _part_list(self) -> list[tuple[PartShape, coal.Transform3s, NDArray[np.float64]]]:
        return [(self.shapes[n], transform3s(T), T) for n, T in self.part_poses.items()]

    @cached_property
    def _part_spheres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The parts' bounding spheres: centres (n, 3) and radii (n,)."""
        centres = np.array(
            [T[:3, :3] @ s.centre + T[:3, 3] for s, _, T in self._part_list]
        ).reshape(-1, 3)
        return centres, np.array([s.radius_m for s, _, _ in self._part_list])

    @cached_property
    def _other_spheres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The other arm's shapes' bounding spheres at ``q_other``: centres, radii."""
        assert self.other is not None and self.q_other is not None
        T_other = self.other.pose(self.q_other)
        return T_other[:, :3, 3].copy(), self.other.bounding_radii

    def T_world_carried(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(4, 4) pose of the carried part at configuration q (from the arm's posed
        flange shape, saving a second forward-kinematics pass)."""
        assert self.carried is not None
        return self.arm.pose(q)[self._flange] @ self._T_flange_shape_part

    def _count(self, n: int = 1) -> None:
        self.counters.checks += n
        if self.phase:
            self.counters.by_phase[self.phase] = self.counters.by_phase.get(self.phase, 0) + n

    def __call__(self, q: NDArray[np.float64]) -> bool:
        """Whether configuration q (6,) is free."""
        return self.first_invalid(np.asarray(q, dtype=float)[None, :]) < 0

    def first_invalid(self, qs: NDArray[np.float64], order: NDArray[np.int64] | None = None) -> int:
        """Which configuration of qs (n, 6), taken in ``order`` (default 0..n-1), is the
        first in collision: its position in ``order``, or -1 when all are free."""
        order = np.arange(len(qs), dtype=np.int64) if order is None else order
        if self._batched is None:
            for step, i in enumerate(order.tolist()):
                if not self.exact_valid(qs[i]):
                    return step
            return -1
        step = self._batched.first_invalid(qs, order)
        self._count(len(order) if step < 0 else step + 1)
        return step

    def exact_valid(self, q: NDArray[np.float64]) -> bool:
        """Whether configuration q (6,) is free, by the exact test of every pair."""
        if self._batched is None:
            self._count()
        carried: list[MeshPose] = list(self._touch)
        T_part = None
        if self.carried is not None:
            T_part = self.T_world_carried(q)
            carried.append((self.carried.shape.model, T_part))
        if self.arm.in_collision(
            q, meshes=self._meshes, carried=carried, other=self.other, q_other=self.q_other
        ):
            return False
        if self.carried is None or T_part is None:
            return True
        return not self._carried_collides(T_part)

    def _carried_collides(self, T: NDArray[np.float64]) -> bool:
        assert self.carried is not None
        shape = self.carried.shape
        centre = T[:3, :3] @ shape.centre + T[:3, 3]
        if self.other is not None and self.q_other is not None:
            centres, radii = self._other_spheres
            gaps = np.linalg.norm(centres - centre, axis=1) - radii
            if gaps.min() < shape.radius_m and self.other.hits_meshes(
                self.q_other, [(shape.model, T)]
            ):
                return True
        tf = transform3s(T)
        for geom, gtf in self._fixed:
            self._res.clear()
            if coal.collide(shape.model, tf, geom, gtf, self._req, self._res):
                return True
        if not self.carried_free:
            return False
        lowest = float((shape.hull @ T[:3, :3].T)[:, 2].min() + T[2, 3])
        if lowest < self.floor_z + self.margin_m:
            return True
        return self._carried_hits_parts(T, tf)

    def _carried_hits_parts(self, T: NDArray[np.float64], tf: coal.Transform3s) -> bool:
        assert self.carried is not None
        shape = self.carried.shape
        if not self._part_list:
            return False
        centre = T[:3, :3] @ shape.centre + T[:3, 3]
        centres, radii = self._part_spheres
        near = np.linalg.norm(centres - centre, axis=1) < radii + shape.radius_m
        for k in np.flatnonzero(near).tolist():
            other, otf, _ = self._part_list[k]
            self._res.clear()
            if coal.collide(shape.model, tf, other.model, otf, self._req, self._res):
                return True
        return False

    def explain(self, q: NDArray[np.float64]) -> str:
        """What configuration q collides with, for messages."""
        names = self._mesh_names
        pairs = self.arm.colliding_pairs(
            q, meshes=self._meshes, other=self.other, q_other=self.q_other
        )
        text = []
        for a, b in pairs:
            if b.startswith("mesh "):
                b = f"part {names[int(b[5:])]!r}"
            text.append(f"{a} with {b}")
        if not text and self.carried is not None:
            text.append(f"the carried part {self.carried.shape.name!r}")
        return ", ".join(dict.fromkeys(text)) or "unknown"
