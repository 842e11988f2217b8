"""The compiled floor test against the numpy form it replaced: the lowest moving
shape's height is the same to the bit (pinned by ``hits_floor`` at a margin of
exactly that height and at the next float above), with suction and jaw tools."""

from __future__ import annotations

import numpy as np

from furniplan.robot import ROBOTIQ_2F85, ROBOTIQ_2F140, default_workcell


def _lowest(arm, q):
    """The numpy form: each moving shape's lowest point over the floor, the least."""
    moving = [i for i, s in enumerate(arm.shapes) if s.link > 0]
    T = arm.pose(q)[moving]
    shapes = [arm.shapes[i] for i in moving]
    r = np.array([s.radius_m for s in shapes])
    h = np.array([s.half_length_m for s in shapes])
    uz = np.abs(T[:, 2, 2])
    capsule = np.array([s.kind == "capsule" for s in shapes])
    side = np.where(capsule, r, r * np.sqrt(np.maximum(0, 1 - uz**2)))
    low = T[:, 2, 3] - h * uz - side
    box = np.array([s.kind == "box" for s in shapes])
    if box.any():
        hk = np.array([s.half_extents for s, b in zip(shapes, box, strict=True) if b])
        low[box] = T[box, 2, 3] - np.sum(np.abs(T[box, 2, :3]) * hk, axis=1)
    return float((low - arm.floor_z).min())


def test_the_compiled_floor_test_keeps_the_heights():
    rng = np.random.default_rng(5)
    cells = (default_workcell(), default_workcell(tools={"A": ROBOTIQ_2F85, "B": ROBOTIQ_2F140}))
    for wc in cells:
        for name in ("A", "B"):
            arm = wc.collision_model(name)
            for _ in range(300):
                q = rng.uniform(-np.pi, np.pi, 6)
                low = _lowest(arm, q)
                arm.margin_m = low
                assert not arm.hits_floor(q)
                arm.margin_m = float(np.nextafter(low, np.inf))
                assert arm.hits_floor(q)
