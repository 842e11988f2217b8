"""The jaws against what they must not touch, exactly with coal on the real
meshes: the fingers and palm against the part itself, open round it and closed
on it (``SelfClearance``); every finger over its travel, closed on the part to
open round it, against the other parts present and the floor (``Clearance``)."""

from __future__ import annotations

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, transform3s
from furniplan.geometry.part import Part
from furniplan.robot.tool import ParallelJawTool


class SelfClearance:
    """The fingers and palm against the part itself."""

    def __init__(self, part: Part) -> None:
        self.model = bvh(part.mesh)
        self.req, self.res = coal.CollisionRequest(), coal.CollisionResult()

    def collides(self, tool: ParallelJawTool, T_part_tcp: NDArray[np.float64], w: float) -> bool:
        """Whether the jaws open round the part, or closed on it (pads then touch
        it, so they are left out), meet the part at grasp ``T_part_tcp``."""
        T_part_flange = T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
        opened = tool.with_opening(tool.approach_width_m(w))
        closed = [s for s in tool.with_opening(w).collision_shapes() if "pad" not in s.name]
        for shape in list(opened.collision_shapes()) + closed:
            box = coal.Box(*(2.0 * np.asarray(shape.half_extents_m, dtype=float)))
            T = T_part_flange @ shape.T_flange_shape
            self.res.clear()
            if coal.collide(self.model, coal.Transform3s(), box, transform3s(T), self.req,
                            self.res):  # fmt: skip
                return True
        return False


class Clearance:
    """The fingers and palm against the other parts present and the floor."""

    def __init__(
        self, part: Part, assembly: Assembly, present: tuple[str, ...] | None, gap: float
    ) -> None:
        others = [
            p
            for p in assembly.parts
            if p.name != part.name and (present is None or p.name in present)
        ]
        self.part = part
        self.gap = gap
        self.names = [p.name for p in others]
        self.models = [bvh(p.mesh) for p in others]
        self.poses = [transform3s(p.T_world_part) for p in others]
        self.bounds = np.array([p.bounds for p in others]).reshape(-1, 2, 3)
        self.req, self.res = coal.CollisionRequest(), coal.CollisionResult()

    def blockers(
        self, tool: ParallelJawTool, T_part_tcp: NDArray[np.float64], w: float
    ) -> set[str]:
        T_part_flange = T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
        hits: set[str] = set()
        # Neighbours and floor: every finger over its travel, closed to open.
        T_world_flange = self.part.T_world_part @ T_part_flange
        for shape in tool.for_grip(w).collision_shapes():
            T = T_world_flange @ shape.T_flange_shape
            h = np.asarray(shape.half_extents_m)
            low = T[2, 3] - float(np.abs(T[2, :3]) @ h)
            if low < self.gap:
                hits.add("the floor")
            r = float(np.linalg.norm(h))
            near = np.all(
                (self.bounds[:, 0] <= T[:3, 3] + r + self.gap)
                & (self.bounds[:, 1] >= T[:3, 3] - r - self.gap),
                axis=1,
            )
            for k in np.flatnonzero(near).tolist():
                if self._collides(self.models[k], self.poses[k], shape, T_world_flange, self.gap):
                    hits.add(repr(self.names[k]))
        return hits

    def _collides(
        self, model: coal.BVHModelOBBRSS, tf: coal.Transform3s, shape, T_frame_flange, gap: float
    ) -> bool:
        box = coal.Box(*(2.0 * np.asarray(shape.half_extents_m, dtype=float)))
        T = T_frame_flange @ shape.T_flange_shape
        self.req.security_margin = gap
        self.res.clear()
        return bool(coal.collide(model, tf, box, transform3s(T), self.req, self.res))
