"""An arm that changes between two parallel grippers in a plan: MuJoCo mounts both on
its flange, their fingers on the same two slides, and switches all but the one on
off; the slides open whichever is on."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from furniplan.robot import ROBOTIQ_2F85, ROBOTIQ_2F140
from furniplan.sim import build_scene, ur_geometry


def test_both_grippers_ride_the_same_slides_and_only_the_one_on_collides() -> None:
    tools = {"2f85": ROBOTIQ_2F85.to_dict(), "2f140": ROBOTIQ_2F140.to_dict()}
    geometry = replace(ur_geometry("ur5", tools={"A": tools["2f85"]}), tool_sets={"A": tools})
    T = np.eye(4)
    T[:3, 3] = (0.5, 0.0, 0.25)
    scene = build_scene({"A": T}, geometry, [])
    m = scene.model
    on = {spec: scene.tool_geoms["A"][spec] for spec in tools}
    assert all(on.values())

    def collides(geoms: list[int]) -> bool:
        return bool(np.all(m.geom_contype[geoms] > 0) and np.all(m.geom_rgba[geoms, 3] > 0))

    def finger_geoms(spec: str) -> list[int]:
        return [g for g in on[spec] if m.body(m.geom_bodyid[g]).name.startswith("A_finger_")]

    # Each gripper has finger geoms, on the arm's two finger bodies.
    for spec in tools:
        bodies = {m.body(m.geom_bodyid[g]).name for g in finger_geoms(spec)}
        assert bodies == {"A_finger_l", "A_finger_r"}, (spec, bodies)
    assert collides(on["2f85"]) and not np.any(m.geom_contype[on["2f140"]])
    scene.set_tool("A", "2f140")
    assert collides(on["2f140"]) and not np.any(m.geom_contype[on["2f85"]])
    # The slides open the 2F-140's fingers, now on, by half the width each side.
    widths = []
    for width in (0.02, 0.12):
        scene.set_jaws("A", width)
        mujoco.mj_kinematics(m, scene.data)
        x = {b: scene.data.xpos[m.body(b).id] for b in ("A_finger_l", "A_finger_r")}
        widths.append(float(np.linalg.norm(x["A_finger_l"] - x["A_finger_r"])))
    assert widths[1] - widths[0] == pytest.approx(0.10, abs=1e-9)
