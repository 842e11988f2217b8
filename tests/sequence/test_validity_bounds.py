"""The removal validity test's cheap bounds tests never call a colliding pose free.

``removal_validity`` asks the collision world only about the obstacles within the part's
radius of its origin, and ``CollisionWorld.penetrates`` only about those whose bounds meet
the part's; both on plain floats. On real meshes, at poses near the final ones (where the
parts touch and press into each other) and scattered about the assembly, they must agree
with the exhaustive answer: every obstacle asked with ``colliding_with``, and the floor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from furniplan.blueprint import load_assembly
from furniplan.geometry import CollisionWorld
from furniplan.sequence import removal_validity

REPO = Path(__file__).resolve().parents[2]
LEKMAN = REPO.parent / "shared" / "data" / "ikea-dev" / "box_lekman_0858"


def _poses(world: CollisionWorld, name: str, rng: np.random.Generator) -> list[np.ndarray]:
    """Poses of ``name``: its final pose nudged (by about its thickness and a few degrees)
    and turned anywhere at points about the assembly."""
    asm = world.assembly
    part = asm.part(name)
    T0 = part.T_world_part
    out = []
    for k in range(40):
        T = np.array(T0, dtype=float)
        if k < 24:
            turn = Rotation.from_rotvec(rng.normal(0.0, 0.05, 3)).as_matrix()
            T[:3, :3] = turn @ T0[:3, :3]
            T[:3, 3] += rng.normal(0.0, part.thickness_m, 3)
        else:
            T[:3, :3] = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
            lo, hi = asm.bounds
            T[:3, 3] = rng.uniform(lo, hi)
        out.append(T)
    return out


def _agree(world: CollisionWorld, seed: int) -> tuple[int, int]:
    """Check every part's poses; (poses tried, poses that collide)."""
    rng = np.random.default_rng(seed)
    tried = hit = 0
    names = world.assembly.names
    for name in names:
        obstacles = tuple(n for n in names if n != name)
        ok = removal_validity(world.assembly, world, name, obstacles)
        for T in _poses(world, name, rng):
            colliding = bool(world.colliding_with(name, T, obstacles))
            assert world.penetrates(name, T, obstacles) == colliding, (name, T)
            assert ok(T) == (not colliding and not world.below_floor(name, T)), (name, T)
            tried += 1
            hit += colliding
    return tried, hit


def test_bounds_tests_agree_with_every_obstacle_asked_on_the_table() -> None:
    world = CollisionWorld(load_assembly(REPO / "examples" / "table", units="mm"))
    tried, hit = _agree(world, seed=1)
    assert 0 < hit < tried  # both verdicts met


@pytest.mark.skipif(not LEKMAN.is_dir(), reason="IKEA data not present")
def test_bounds_tests_agree_with_every_obstacle_asked_on_lekman() -> None:
    world = CollisionWorld(load_assembly(LEKMAN, units="m"))
    tried, hit = _agree(world, seed=2)
    assert 0 < hit < tried
