"""Parallel-jaw grasps found on generated parts, each checked independently of the
search: the fingers and palm free of the part with the jaws open round it and
closed on it (coal, on the real mesh), the pads closing square on its faces (the
simulator's pick check), and friction holding its weight's torque at the data
sheet's grip force (μ = 0.5).

A rectangular frame of 20 mm bars and a U-shaped bar are gripped across a bar.
A light sheet-metal dish (a 1.6 mm plate round a thin funnel) shows the search
in rounds: the funnel's slanted walls make many small families of pairs, so the
first round of pairs, nearest the centre of mass, is all funnel; a later round
pinches the plate at its rim.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_in_place, box, difference, union

import furniplan.grasps.jaws.antipodal as antipodal
import furniplan.grasps.jaws.search as jaw_search
from furniplan.geometry import bvh, transform3s
from furniplan.grasps import Friction, antipodal_candidates
from furniplan.robot import ROBOTIQ_2F85, ParallelJawTool
from furniplan.sim import jaws_on_surface


def frame() -> trimesh.Trimesh:
    """300 × 200 mm outside, bars 20 mm wide and 20 mm thick."""
    return difference(box((0.3, 0.2, 0.02), (0, 0, 0)), box((0.26, 0.16, 0.04), (0, 0, 0)))


def u_bar() -> trimesh.Trimesh:
    """A U of 20 mm bars, 200 × 100 mm, open towards −y."""
    return difference(box((0.2, 0.1, 0.02), (0, 0, 0)), box((0.16, 0.08, 0.04), (0, -0.02, 0)))


def dish() -> trimesh.Trimesh:
    """A 1.6 mm plate, 190 mm across, round a funnel of 1.5 mm sheet below it."""
    plate = trimesh.creation.annulus(r_min=0.03, r_max=0.095, height=0.0016, sections=48)
    flip = trimesh.transformations.rotation_matrix(math.pi, [1, 0, 0])
    outer = trimesh.creation.cone(radius=0.06, height=0.06, sections=48).apply_transform(flip)
    inner = trimesh.creation.cone(radius=0.0585, height=0.0585, sections=48).apply_transform(flip)
    outer.apply_translation([0, 0, 0.0008])
    inner.apply_translation([0, 0, 0.0009])
    funnel = difference(outer, inner, box((0.3, 0.3, 0.1), (0, 0, -0.07)))
    return union(plate, funnel)


def lifted(name: str, mesh: trimesh.Trimesh):
    """The part alone, half a metre above the floor."""
    asm = assembly_in_place({name: mesh.apply_translation([0.0, 0.0, 0.5])})
    return asm, asm.parts[0]


def _collides(mesh: trimesh.Trimesh, tool: ParallelJawTool, T_part_tcp, opening: float,
              pads: bool) -> bool:  # fmt: skip
    model = bvh(mesh)
    T_part_flange = T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    for s in tool.with_opening(opening).collision_shapes():
        if "pad" in s.name and not pads:
            continue
        res.clear()
        T = T_part_flange @ s.T_flange_shape
        shape = coal.Box(*(2.0 * np.asarray(s.half_extents_m)))
        if coal.collide(model, coal.Transform3s(), shape, transform3s(T), req, res):
            return True
    return False


def assert_checked(part, tool: ParallelJawTool, grasps) -> None:
    """Every grasp: free of the part open and closed, square where the pads close,
    and held against its weight's torque about the grasp axis."""
    assert grasps
    mass = part.volume_m3 * Friction().density_kg_m3
    pad = (tool.pad_width_m, tool.pad_length_m)
    for c in grasps:
        T, w = c.grasp.T_part_tcp, c.grasp.width_m
        opening = tool.approach_width_m(w)
        assert not _collides(part.mesh, tool, T, opening, pads=True)
        assert not _collides(part.mesh, tool, T, w, pads=False)
        miss_mm, angle_deg = jaws_on_surface(part.mesh, T, opening, pad)
        assert miss_mm <= 1.0 and angle_deg < 0.25
        # The torque about the grasp axis through the middle of where both pads
        # touch the part, against that patch's torsional friction.
        centre, r_eff = contact_patch(part.mesh, tool, T, w)
        lever = float(np.linalg.norm(np.cross(-centre, T[:3, 0])))
        assert mass * 9.81 * lever <= 2.0 * 0.5 * tool.grip_force_n * r_eff * 1.02


def contact_patch(mesh: trimesh.Trimesh, tool: ParallelJawTool, T, w: float):
    """(centre (3,) in the part frame, mean distance from it) of the points of a
    2 mm grid over the pads' faces, closed ``w`` apart, that lie on the part's
    surface (within 0.3 mm) on both pads."""
    n = 2
    gy = (np.arange(round(tool.pad_width_m * 1e3 / n)) + 0.5) * n * 1e-3 - 0.5 * tool.pad_width_m
    gz = (np.arange(round(tool.pad_length_m * 1e3 / n)) + 0.5) * n * 1e-3
    gz -= 0.5 * tool.pad_length_m
    yy, zz = (a.ravel() for a in np.meshgrid(gy, gz))
    on = []
    for s in (1.0, -1.0):
        pts = T[:3, 3] + s * 0.5 * w * T[:3, 0] + yy[:, None] * T[:3, 1] + zz[:, None] * T[:3, 2]
        _, dist, _ = trimesh.proximity.closest_point(mesh, pts)
        on.append(dist <= 3e-4)
    both = on[0] & on[1]
    assert both.any()
    yz = np.column_stack([yy[both], zz[both]])
    mid = yz.mean(axis=0)
    centre = T[:3, 3] + mid[0] * T[:3, 1] + mid[1] * T[:3, 2]
    return centre, float(np.linalg.norm(yz - mid, axis=1).mean())


@pytest.mark.parametrize("make", [frame, u_bar])
def test_a_frame_and_a_u_bar_are_gripped_across_a_bar(make) -> None:
    asm, part = lifted(make.__name__, make())
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    widths = np.array([c.grasp.width_m for c in grasps])
    assert np.any(np.abs(widths - 0.02) < 1e-4)  # across a 20 mm bar


def test_a_sheet_dish_is_pinched_at_its_rim_by_a_later_round(monkeypatch) -> None:
    def pinches() -> tuple[int, np.ndarray]:
        antipodal.forget_searches()
        asm, part = lifted("dish", dish())
        grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
        if grasps:  # a flat pad in the funnel touches its facets' edges: none may hold it
            assert_checked(part, ROBOTIQ_2F85, grasps)
        sheet = [c for c in grasps if abs(c.grasp.T_part_tcp[2, 0]) > 0.99]
        r = np.array([np.linalg.norm(c.grasp.T_part_tcp[:2, 3]) for c in sheet])
        return len(sheet), r

    monkeypatch.setattr(jaw_search, "ROUNDS", 1)
    assert pinches()[0] == 0  # the first round: the funnel only
    monkeypatch.undo()
    n, r = pinches()
    assert n and np.all(r > 0.095 - 0.02)  # the plate pinched from outside, near its rim
