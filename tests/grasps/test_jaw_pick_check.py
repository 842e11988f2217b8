"""Jaws closing on a part with a bore between the pads: the simulator's pick check
and the grasp search meet the faces the pads close on from outside, not the bore.

A 30 × 30 × 60 mm post with a 4 mm screw bore along its length (the legs of many
tables are made so): a grasp across the post's outer faces, its axis through the
bore slightly off the bore's centre line, holds it. A ray cast from the TCP, which
lies inside the bore, first meets the bore's wall at a slant; the pads never touch
it.
"""

from __future__ import annotations

import numpy as np
import trimesh
from fixtures_geometry import assembly_from_meshes, box, difference

from furniplan.grasps import antipodal_candidates, pad_patches, square_at_tcp
from furniplan.robot import ROBOTIQ_2F85
from furniplan.sim import jaws_on_surface


def bored_post() -> trimesh.Trimesh:
    """30 × 30 × 60 mm, a 4 mm bore along z through its middle, centred at the origin."""
    bore = trimesh.creation.cylinder(radius=0.002, height=0.08, sections=16)
    return difference(box((0.03, 0.03, 0.06), (0.0, 0.0, 0.0)), bore)


def across(offset_m: float) -> np.ndarray:
    """T_part_tcp: the grasp axis along x, ``offset_m`` off the bore's axis in y,
    the approach down (−z)."""
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[:3, 3] = [0.0, offset_m, 0.0]
    return T


def test_the_first_surface_the_tcp_sees_is_the_bore_wall_at_a_slant() -> None:
    mesh = bored_post()
    T = across(0.0015)
    hit, _, tri = mesh.ray.intersects_location([T[:3, 3]], [T[:3, 0]], multiple_hits=False)
    assert np.linalg.norm(hit[0] - T[:3, 3]) < 0.003
    assert abs(mesh.face_normals[tri[0]] @ T[:3, 0]) < 0.9  # tens of degrees off square


def test_the_pick_check_meets_the_outer_faces_the_pads_close_on() -> None:
    mesh = bored_post()
    for offset in (0.0, 0.0015, -0.001):
        miss_mm, angle_deg = jaws_on_surface(mesh, across(offset), 0.04)
        assert miss_mm == 0.0 and angle_deg < 0.25
    # Jaws opened narrower than the post start inside it: a miss, by how much.
    miss_mm, _ = jaws_on_surface(mesh, across(0.0015), 0.02)
    assert abs(miss_mm - 5.0) < 0.01
    # Nothing between the pads: they meet nothing.
    away = across(0.0)
    away[:3, 3] = [0.0, 0.1, 0.0]
    assert jaws_on_surface(mesh, away, 0.04)[0] == float("inf")


def test_grasps_across_the_bore_are_kept_and_every_grasp_found_is_square() -> None:
    asm = assembly_from_meshes("post", {"post": bored_post().apply_translation([0, 0, 0.5])})
    part = asm.parts[0]
    # Across the outer faces, the axis through the bore: the pads meet square faces.
    frames = np.array([across(off) for off in (0.0, 0.0015, -0.001)])
    widths = np.full(len(frames), 0.03)
    assert square_at_tcp(part.mesh, ROBOTIQ_2F85, frames, widths).all()
    # Jaws opened narrower than the post would start inside it.
    assert not square_at_tcp(part.mesh, ROBOTIQ_2F85, frames, np.full(3, 0.01)).any()
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert grasps
    found = np.array([c.grasp.T_part_tcp for c in grasps])
    found_w = np.array([c.grasp.width_m for c in grasps])
    # Over the pads' faces (a grasp by the fingertips at the post's end has its TCP
    # beyond the part): every pad point that touches meets a square face.
    assert pad_patches(part.mesh, ROBOTIQ_2F85, found, found_w)[0].all()
    pad = (ROBOTIQ_2F85.pad_width_m, ROBOTIQ_2F85.pad_length_m)
    for T, w in zip(found, found_w, strict=True):
        opening = ROBOTIQ_2F85.approach_width_m(w)
        miss_mm, angle_deg = jaws_on_surface(part.mesh, T, opening, pad)
        assert miss_mm <= 1.0 and angle_deg < 0.25


def test_the_pad_check_over_the_pads_meets_the_post_by_the_fingertips() -> None:
    mesh = bored_post()
    pad = (ROBOTIQ_2F85.pad_width_m, ROBOTIQ_2F85.pad_length_m)
    # Across the post, the approach down onto its top end, the TCP 9 mm above it: the
    # pads' lower 9 mm hold the post, the axis through the TCP misses it.
    T = across(0.0)
    T[:3, 3] = [0.0, 0.0, 0.039]
    assert jaws_on_surface(mesh, T, 0.04)[0] == float("inf")
    miss_mm, angle_deg = jaws_on_surface(mesh, T, 0.04, pad)
    assert miss_mm == 0.0 and angle_deg < 0.25
    ok, centre, r_eff, overlap = pad_patches(mesh, ROBOTIQ_2F85, T[None], np.array([0.03]))[:4]
    assert ok[0] and abs(overlap[0] - 0.009) < 1e-9  # six 1.5 mm rows of pad points
    assert abs(centre[0, 2] - 0.0255) < 1e-6  # the middle of those rows, below the TCP
    assert 0.0 < r_eff[0] < 0.5 * ROBOTIQ_2F85.pad_width_m
    # Only 4 mm of the pads on the post: too little.
    T[:3, 3] = [0.0, 0.0, 0.044]
    assert not pad_patches(mesh, ROBOTIQ_2F85, T[None], np.array([0.03]))[0][0]
    # Jaws opened narrower than the post: the pads start inside it.
    T[:3, 3] = [0.0, 0.0, 0.04]
    assert jaws_on_surface(mesh, T, 0.02, pad)[0] > 1.0
