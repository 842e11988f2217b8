"""The joint housings of each arm, round about the next joint's axis, are found as
such, and nothing else: the replay bounds them against later links from that link."""

from __future__ import annotations

import numpy as np

from furniplan.sim import build_scene, lifted_links, ur_geometry


def test_the_housings_on_a_joint_axis_are_lifted_and_nothing_else() -> None:
    scene = build_scene({"A": np.eye(4)}, ur_geometry("ur5e"), [])
    links = np.array([e.link or 0 if e.kind == "arm" else 0 for e in scene.geom_entity])
    links = np.minimum(links, 6)
    lifted = lifted_links(scene.model, links)
    names = [s.name if s is not None else "" for s in scene.geom_shape]
    up = {n for n, a, b in zip(names, links, lifted, strict=True) if b != a}
    assert up == {"shoulder_joint", "elbow_joint", "wrist1_joint", "wrist2_joint",
                  "wrist3_joint"}  # fmt: skip
    for n, a, b in zip(names, links, lifted, strict=True):
        assert b == a + (n in up)
