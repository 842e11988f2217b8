"""The shortcuts inside the removal checks agree with the collision world on real meshes.

The grooved cabinet (its back held in grooves of the sides and bottom, a
generated model) has sliding contacts and exact fits, where a shortcut that is
wrong shows: the slides' swept blockers, the removal query's validity test
with its reach test, and OMPL's quaternion turned into a matrix.
"""

from __future__ import annotations

import numpy as np
import pytest
from fixtures_geometry import assembly_in_place, box_between
from scipy.spatial.transform import Rotation

from furniplan.blueprint import load_assembly
from furniplan.config import Tolerances
from furniplan.geometry import Assembly, CollisionWorld, analyse_contacts
from furniplan.models import write_model
from furniplan.motion import quaternion_matrix, quaternion_pose
from furniplan.sequence import MoveLibrary, pareto_slides, part_radius_m, removal_validity

TOL = Tolerances()


@pytest.fixture(scope="module")
def cabinet(tmp_path_factory) -> tuple[Assembly, CollisionWorld]:
    folder = tmp_path_factory.mktemp("cabinet")
    write_model("cabinet", folder, overwrite=True)
    assembly = load_assembly(folder, units="mm")
    return assembly, CollisionWorld(assembly, TOL)


@pytest.fixture(scope="module")
def roofed_block() -> tuple[Assembly, CollisionWorld]:
    """A block under a roof, fenced all round: its ways out are slides (out from under
    the roof, then up)."""
    assembly = assembly_in_place(
        {
            "base": box_between([-0.6, -0.6, 0.0], [0.6, 0.6, 0.05]),
            "block": box_between([-0.1, -0.1, 0.05], [0.1, 0.1, 0.25]),
            "roof": box_between([-0.2, -0.2, 0.25], [0.2, 0.2, 0.3]),
            "wall_left": box_between([-0.6, -0.6, 0.05], [-0.5, 0.6, 0.4]),
            "wall_right": box_between([0.5, -0.6, 0.05], [0.6, 0.6, 0.4]),
            "wall_back": box_between([-0.5, 0.5, 0.05], [0.5, 0.6, 0.4]),
            "wall_front": box_between([-0.5, -0.6, 0.05], [0.5, -0.5, 0.4]),
        }
    )
    return assembly, CollisionWorld(assembly, TOL)


def test_quaternion_matrix_matches_scipy_and_normalises():
    for q in Rotation.random(200, random_state=3).as_quat():
        x, y, z, w = q
        expected = Rotation.from_quat(q).as_matrix()
        assert np.allclose(quaternion_matrix(w, x, y, z), expected, atol=1e-12)
        assert np.allclose(quaternion_matrix(3 * w, 3 * x, 3 * y, 3 * z), expected, atol=1e-12)


def test_quaternion_pose_is_the_rotation_and_the_position_in_one_pose():
    rng = np.random.default_rng(5)
    for q in Rotation.random(50, random_state=4).as_quat():
        x, y, z, w = (float(v) for v in 2 * q)
        p = tuple(float(v) for v in rng.normal(size=3))
        T = quaternion_pose((w, x, y, z), p)
        assert T.shape == (4, 4) and T.dtype == np.float64
        assert np.array_equal(T[:3, :3], quaternion_matrix(w, x, y, z))
        assert np.array_equal(T[:3, 3], p) and np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def _poses_near(assembly: Assembly, name: str, rng: np.random.Generator, n: int):
    """Poses of ``name``: small turns and shifts off its final pose (in contact, in its
    grooves) and wide ones (partly out, or clear of the assembly)."""
    T0 = assembly.part(name).T_world_part
    size = assembly.largest_dimension_m
    for k in range(n):
        scale = (0.002, 0.05, 0.6)[k % 3]
        T = T0.copy()
        R = Rotation.from_rotvec(rng.normal(size=3) * scale).as_matrix()
        T[:3, :3] = R @ T0[:3, :3]
        T[:3, 3] = T0[:3, 3] + rng.normal(size=3) * scale * size
        yield T


def test_removal_validity_agrees_with_the_collision_world(cabinet):
    assembly, world = cabinet
    rng = np.random.default_rng(7)
    outcomes = set()
    for name in assembly.names:
        obstacles = tuple(sorted(set(assembly.names) - {name}))
        ok = removal_validity(assembly, world, name, obstacles)
        for T in _poses_near(assembly, name, rng, 60):
            expected = not world.below_floor(name, T) and not world.penetrates(name, T, obstacles)
            assert ok(T) == expected, (name, T)
            outcomes.add(expected)
    assert outcomes == {True, False}  # both kinds of pose were met


def test_validity_with_every_obstacle_out_of_reach_is_only_the_floor(cabinet):
    assembly, world = cabinet
    name = assembly.names[0]
    obstacles = tuple(sorted(set(assembly.names) - {name}))
    ok = removal_validity(assembly, world, name, obstacles)
    T = assembly.part(name).T_world_part.copy()
    far = 3.0 * (assembly.largest_dimension_m + part_radius_m(assembly, name))
    T[:3, 3] = (far, far, far)
    assert ok(T)
    T[2, 3] = -far
    assert not ok(T)


@pytest.mark.parametrize("scene", ["cabinet", "roofed_block"])
def test_swept_slide_blockers_are_real_and_slides_it_calls_free_certify(scene, request):
    """Every blocker a slide's sweep reports makes that slide collide (path_free, the
    certified check, agrees), and here every slide swept free of a part is certified
    free of it too. (A graze between two of the sweep's checks could be missed in
    general; ``MoveLibrary._certify`` catches it on the move the search picks.)"""
    assembly, world = request.getfixturevalue(scene)
    library = MoveLibrary(assembly, world, analyse_contacts(assembly, TOL), TOL)
    slides = [m for name in assembly.names for m in library.swept_slides(name, [])]
    assert slides, "the scene has slides to test"
    blocked = 0
    for move in slides:
        for other in sorted(set(assembly.names) - {move.part}):
            certified_free = world.path_free(move.part, move.poses, [other], floor=False) is None
            if other in move.blockers:
                blocked += 1
                assert not certified_free, (move.label, other)
            else:
                assert certified_free, (move.label, other)
    assert blocked > 0


def test_slides_a_line_dominates_are_skipped_as_pareto_would_drop_them(roofed_block):
    assembly, world = roofed_block
    library = MoveLibrary(assembly, world, analyse_contacts(assembly, TOL), TOL)
    kept = 0
    for name in assembly.names:
        lines = library.lines(name)
        early = pareto_slides(library.swept_slides(name, lines), lines)
        late = pareto_slides(library.swept_slides(name, []), lines)
        assert [(m.label, m.blockers) for m in early] == [(m.label, m.blockers) for m in late]
        kept += len(early)
    assert kept > 0  # some slide is not dominated: the block's way out
