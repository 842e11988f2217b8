"""The validator's staged-part check on a table: a part overhanging the edge rests on
what of it lies on the top, and is tilted about the table's edge, not its own."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from furniplan.sim import (
    TILT_DEG,
    PartBody,
    SceneOptions,
    build_scene,
    pose_error,
    tilted,
    ur_geometry,
)

# A table whose top ends at x = 0; a 60 × 20 cm plank, 2 cm thick.
TOP = (-1.0, -1.0, 0.0, 1.0)
TABLE = (0.75, TOP)


def plank() -> trimesh.Trimesh:
    return trimesh.creation.box((0.6, 0.2, 0.02))


def staged_at(x: float) -> np.ndarray:
    """The plank lying flat, its centre of mass at x (the table's edge at 0)."""
    T = np.eye(4)
    T[:3, 3] = (x, 0.0, 0.01)
    return T


def turned_after(T0: np.ndarray, seconds: float = 2.0) -> float:
    """Degrees the plank let go at ``T0`` on the table has turned after ``seconds``."""
    scene = build_scene(
        {},
        ur_geometry("ur5"),
        [PartBody("plank", (plank(),), T0)],
        options=SceneOptions(table=TABLE),
    )
    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
    return pose_error(scene.part_pose("plank"), staged_at(float(T0[0, 3])))[1]


def test_an_overhanging_part_is_tilted_about_the_table_edge() -> None:
    # Its centre of mass 5 cm inside the edge: nearer it than its own sides.
    T = tilted(staged_at(-0.05), plank(), TILT_DEG, top=TOP)
    # About the table's edge (x = 0), where it would go over: the end on the table
    # lifts, the overhanging end dips past the top, the bottom at the edge stays put.
    # (The plank's bottom at x = -0.4, 0 and 0.2 in the world, in its own frame.)
    bottom = np.array([[-0.35, 0.0, -0.01], [0.05, 0.0, -0.01], [0.25, 0.0, -0.01]])
    z = (bottom @ T[:3, :3].T + T[:3, 3])[:, 2]
    assert z[0] > 0.01 and z[1] == pytest.approx(0.0, abs=1e-9) and z[2] < 0.0
    # Without the table, its support is its own bottom: the line at x = 0 lifts too.
    T_floor = tilted(staged_at(-0.05), plank(), TILT_DEG)
    z = (bottom @ T_floor[:3, :3].T + T_floor[:3, 3])[:, 2]
    assert z[1] > 1e-3


def test_mujoco_keeps_an_overhanging_part_on_the_table_while_its_mass_is_over_it() -> None:
    inside = staged_at(-0.05)
    assert turned_after(tilted(inside, plank(), TILT_DEG, top=TOP)) < 1.0
    # Its centre of mass 2 cm past the edge: it goes over the edge at once.
    assert turned_after(staged_at(0.02)) > 20.0
