"""The checker's suction tool is the tool's own shape: a tube ending flat where the cup
begins, so a cup narrower than the tube may work close beside another part."""

from __future__ import annotations

import coal
import numpy as np

from furniplan.check import Arm


def _hits(shape, box: coal.Box, centre: np.ndarray) -> bool:
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    at = coal.Transform3s(shape.R[0], shape.c[0])
    return coal.collide(shape.geom, at, box, coal.Transform3s(np.eye(3), centre), req, res)


def test_nothing_of_the_tool_reaches_past_its_tube_over_a_narrow_cup():
    arm = Arm("A", np.eye(4), tool_length_m=0.12, cup_radius_m=0.0075)
    F = arm.frames_many(np.zeros((1, 6)))
    shapes = {s.name: s for s in arm.shapes(F, np.zeros(1), 0.0)}
    T = F[0, 6] @ arm.T_flange_tcp
    axis, side = T[:3, 2], T[:3, 0]
    # A 2 mm cube 10 mm back from the cup's face and 12 mm off its axis: beside the
    # 7.5 mm cup, below the 16 mm tube that ends 20 mm back.
    point = T[:3, 3] - 0.010 * axis + 0.012 * side
    cube = coal.Box(0.002, 0.002, 0.002)
    assert not any(_hits(s, cube, point) for s in shapes.values())
    # The same cube 25 mm back is inside the tube.
    assert _hits(shapes["tool"], cube, T[:3, 3] - 0.025 * axis + 0.012 * side)
