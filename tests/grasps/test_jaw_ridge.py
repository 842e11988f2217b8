"""Parallel jaws on the ridges of a faceted part (``jaw_pads.ridge_points``).

A round rod exported with few facets may have no facet square to the grip: a ring
lying flat whose facets meet in an edge at its bottom has its facets 9° either
side of level, and the fingers, coming down to it, close on the edges between
facets. The round surface the facets stand for is tangent to the pads there, and
squeezing turns the rod towards a facet by less than the pads' rubber gives, so
the ridge bears. A square bar held across its corners would turn 45° and is
refused. Both are checked against the simulator's pick check too.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh
from fixtures_geometry import assembly_in_place
from test_jaw_sampling import assert_checked

from furniplan.errors import NoPlanPossible
from furniplan.grasps import antipodal_candidates, pad_patches
from furniplan.robot import ROBOTIQ_2F85
from furniplan.sim import jaws_on_surface
from furniplan.staging import tool_resting_rotation

PAD = (ROBOTIQ_2F85.pad_width_m, ROBOTIQ_2F85.pad_length_m)
SIDES = 20  # a 12.6 mm rod's facets, as the chair's ring has them


def ring(major_m: float = 0.14, minor_m: float = 0.0063, segments: int = 48) -> trimesh.Trimesh:
    """A flat ring of a ``SIDES``-sided rod about +z, an edge of its section at the
    bottom, the top, the inside and the outside: no facet is level or upright."""
    a = 2 * np.pi * np.arange(segments) / segments
    b = 2 * np.pi * np.arange(SIDES) / SIDES  # the section's corners, one at b = 0
    r = major_m + minor_m * np.cos(b)[None, :]
    x, y = r * np.cos(a)[:, None], r * np.sin(a)[:, None]
    v = np.stack([x, y, np.broadcast_to(minor_m * np.sin(b), x.shape)], axis=2).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(segments), np.arange(SIDES), indexing="ij")
    p, q = i * SIDES + j, ((i + 1) % segments) * SIDES + j
    p2, q2 = i * SIDES + (j + 1) % SIDES, ((i + 1) % segments) * SIDES + (j + 1) % SIDES
    faces = np.concatenate([np.stack([p, q, q2], -1), np.stack([p, q2, p2], -1)]).reshape(-1, 3)
    mesh = trimesh.Trimesh(v, faces, process=True)
    trimesh.repair.fix_normals(mesh)
    assert mesh.is_volume
    return mesh


def across(width_m: float) -> tuple[np.ndarray, np.ndarray]:
    """One grasp frame through the part's origin: the grasp axis along y, the fingers
    coming down, the pads' width along x; and its width."""
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]).T
    return T[None], np.array([width_m])


def test_a_faceted_rod_held_across_two_edges_bears_on_them() -> None:
    rod = trimesh.creation.cylinder(radius=0.0063, height=0.2, sections=SIDES)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    # The cylinder's section has a corner on +y: its edges, not facets, face the pads.
    corners = rod.vertices[np.abs(rod.vertices[:, 1]) > 0.0063 - 1e-6]
    assert len(corners)
    T, w = across(2 * 0.0063)
    found = pad_patches(rod, ROBOTIQ_2F85, T, w)
    assert found.ok[0] and found.line[0], found.why
    assert found.slant_deg[0] == 0.0  # the ridge pushes back square to the pads
    miss_mm, angle_deg = jaws_on_surface(rod, T[0], ROBOTIQ_2F85.approach_width_m(w[0]), PAD)
    assert miss_mm <= 1.0 and angle_deg < 0.25


def test_a_square_bar_held_across_its_corners_is_refused() -> None:
    bar = trimesh.creation.box([0.2, 0.02, 0.02])
    bar.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 4, [1, 0, 0]))
    T, w = across(0.02 * math.sqrt(2))
    found = pad_patches(bar, ROBOTIQ_2F85, T, w)
    assert not found.ok[0] and found.why[0] == "slanted"
    _, angle_deg = jaws_on_surface(bar, T[0], ROBOTIQ_2F85.approach_width_m(w[0]), PAD)
    assert angle_deg > 30.0


def test_a_ring_lying_flat_is_picked_on_its_ridges_clear_of_the_floor() -> None:
    """A 12.6 mm ring lying flat is gripped by the pads' tips, 3 mm above the floor,
    on the edges either side of its rod (it could not be before: its facets are 9°
    off the fingers)."""
    mesh = ring()
    asm = assembly_in_place({"ring": mesh.copy().apply_translation([0.0, 0.0, 0.0063])})
    part = asm.parts[0]
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    staged = []
    for c in grasps:
        try:
            R = tool_resting_rotation(part, c.grasp, ROBOTIQ_2F85)
        except NoPlanPossible:
            continue
        staged.append((c, R))
    assert staged, "no grasp lets the ring wait on the floor"
    T = np.array([c.grasp.T_part_tcp for c, _ in staged])
    w = np.array([c.grasp.width_m for c, _ in staged])
    found = pad_patches(part.mesh, ROBOTIQ_2F85, T, w)
    assert found.ok.all() and found.line.all()
    # Lying flat (its axis up), the fingers straight down on the rod's level edges.
    for (_, R), Ti in zip(staged, T, strict=True):
        assert abs((R @ [0.0, 0.0, 1.0])[2]) > 0.999
        assert abs((R @ Ti[:3, 2])[2]) > 0.999
