"""Parallel jaws on round parts: a solid rod and a tube, faceted as CAD exports
them, each gripped across its diameter.

Flat pads meet a round part along a line across the pads (on its faceted mesh,
the one facet square to the grip, the next ones curving away). A rod's facet is
narrower than the rows of pad points the pick check closes, and a tube's spans
fewer rows than a flat face must: both are held by that line, checked here
independently of the search (``assert_checked``: the fingers and palm free of
the part, the simulator's pick check square where the pads close, friction
holding the weight's torque), and the line's torsion is taken along the line
alone. A tapered tube, whose opposite faces are not parallel, is held by the
pads' compliance (``tests/grasps/test_jaw_compliance.py``).
"""

from __future__ import annotations

import numpy as np
import trimesh
from test_jaw_sampling import assert_checked, lifted

from furniplan.grasps import antipodal_candidates, pad_patches
from furniplan.robot import ROBOTIQ_2F85

ALONG_X = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])


def rod() -> trimesh.Trimesh:
    """A 12 mm rod, 200 mm long, along x: 40 facets, each under 1 mm wide."""
    return trimesh.creation.cylinder(radius=0.006, height=0.2, sections=40).apply_transform(ALONG_X)


def tube(taper_deg: float = 0.0) -> trimesh.Trimesh:
    """A tube 50 mm across with 3 mm walls, 300 mm long, along x: 24 facets 6.5 mm
    wide; with ``taper_deg``, narrowing that much (each side) towards +x."""
    mesh = trimesh.creation.annulus(r_min=0.022, r_max=0.025, height=0.3, sections=24)
    v = mesh.vertices.copy()
    v[:, :2] *= 1.0 - np.tan(np.radians(taper_deg)) * (v[:, 2:] + 0.15) / 0.025
    return trimesh.Trimesh(v, mesh.faces).apply_transform(ALONG_X)


def line_contacts(part, grasps) -> np.ndarray:
    T = np.array([c.grasp.T_part_tcp for c in grasps])
    w = np.array([c.grasp.width_m for c in grasps])
    return pad_patches(part.mesh, ROBOTIQ_2F85, T, w)


def test_a_thin_rod_is_held_by_a_line_across_the_pads() -> None:
    asm, part = lifted("rod", rod())
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    widths = np.array([c.grasp.width_m for c in grasps])
    across = 2 * 0.006 * np.cos(np.pi / 40)  # between opposite facets
    assert np.all(np.abs(widths - across) < 1e-4)
    found = line_contacts(part, grasps)
    assert found.ok.all()
    # From the side, at its middle (not only by its ends, the fingers along it).
    side = np.array([abs(c.grasp.T_part_tcp[0, 2]) < 0.1 for c in grasps])
    middle = np.array([abs(c.grasp.T_part_tcp[0, 3]) < 0.005 for c in grasps])
    assert np.any(side & middle & found.line)
    # Along the line alone (5 points across 22 mm pads: 5.3 mm), not over the pads.
    line = found.line
    assert np.all(found.r_eff[line] <= 0.25 * ROBOTIQ_2F85.pad_width_m + 1e-9)
    assert np.all(found.r_eff[line] <= 0.5 * widths[line])


def test_a_tube_is_held_across_its_outer_walls() -> None:
    asm, part = lifted("tube", tube())
    grasps = antipodal_candidates(part, asm, ROBOTIQ_2F85, present=())
    assert_checked(part, ROBOTIQ_2F85, grasps)
    widths = np.array([c.grasp.width_m for c in grasps])
    assert np.any(np.abs(widths - 2 * 0.025 * np.cos(np.pi / 24)) < 1e-4)
    found = line_contacts(part, grasps)
    assert found.ok.all()
    middle = np.array([abs(c.grasp.T_part_tcp[0, 3]) < 0.005 for c in grasps])
    assert np.any(middle & found.line)
