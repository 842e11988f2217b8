"""The jaws against what they must not touch, exactly with coal on the real
meshes: the fingers and palm against the part itself, open round it and closed
on it (``SelfClearance``); every finger over its travel, closed on the part to
open round it, against the other parts present and the floor (``Clearance``)."""

from __future__ import annotations

from functools import lru_cache

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh, transform3s
from furniplan.geometry.part import Part
from furniplan.robot.tool import ParallelJawTool, ToolShape

# A tool's boxes at one width, made once: a search asks for the same few widths
# thousands of times (every approach angle of a pair grips it as wide).
_Box = tuple[ToolShape, coal.Box]


@lru_cache(maxsize=4096)
def _boxes(tool: ParallelJawTool, width_m: float, grip_m: float | None) -> tuple[_Box, ...]:
    shapes = tool.with_opening(width_m, grip_m).collision_shapes()
    return tuple((s, coal.Box(*(2.0 * np.asarray(s.half_extents_m, dtype=float)))) for s in shapes)


@lru_cache(maxsize=64)
def _T_tcp_flange(tool: ParallelJawTool) -> NDArray[np.float64]:
    return np.asarray(np.linalg.inv(tool.T_flange_tcp), dtype=np.float64)


class SelfClearance:
    """The fingers and palm against the part itself."""

    def __init__(self, part: Part) -> None:
        self.model = bvh(part.mesh)
        self.req, self.res = coal.CollisionRequest(), coal.CollisionResult()

    def collides(self, tool: ParallelJawTool, T_part_tcp: NDArray[np.float64], w: float) -> bool:
        """Whether the jaws open round the part, or closed on it (pads then touch
        it, so they are left out), meet the part at grasp ``T_part_tcp``."""
        T_part_flange = T_part_tcp @ _T_tcp_flange(tool)
        opened = _boxes(tool, tool.approach_width_m(w), None)
        closed = [(s, box) for s, box in _boxes(tool, w, None) if "pad" not in s.name]
        for shape, box in list(opened) + closed:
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
        T_part_flange = T_part_tcp @ _T_tcp_flange(tool)
        hits: set[str] = set()
        # Neighbours and floor: every finger over its travel, closed to open.
        T_world_flange = self.part.T_world_part @ T_part_flange
        grip = tool.for_grip(w)
        for shape, box in _boxes(tool, grip.opening_m, grip.grip_m):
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
                if self._collides(self.models[k], self.poses[k], box, T):
                    hits.add(repr(self.names[k]))
        return hits

    def _collides(
        self, model: coal.BVHModelOBBRSS, tf: coal.Transform3s, box: coal.Box, T_world_box
    ) -> bool:
        self.req.security_margin = self.gap
        self.res.clear()
        return bool(coal.collide(model, tf, box, transform3s(T_world_box), self.req, self.res))
