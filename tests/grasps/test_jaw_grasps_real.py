"""Parallel jaws on real furniture parts (../shared/data/ikea-dev, read in place):
grasps of thin panels and tubes, refusals that say whether they are proven, and
staging a jawed part on a stable side.

Each part is taken alone, far above the floor, as the "no tool grasps it even
alone" check does; every grasp found is checked again here with coal on the
real mesh, independently of the search: the palm and the finger links are
free of the part with the jaws open round it and closed on it, and the pads,
open, are free too.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import coal
import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig, Tolerances
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.geometry import Assembly, build_part, bvh, transform3s
from furniplan.grasps import (
    Grasp,
    antipodal_candidates,
    antipodal_pairs,
    explain_no_antipodal_proof,
    pad_patches,
)
from furniplan.robot import ROBOTIQ_2F85, ROBOTIQ_2F140, ParallelJawTool
from furniplan.staging import support_of, tool_resting_rotation
from furniplan.two_arm import check_graspable

IKEA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ikea-dev"
pytestmark = pytest.mark.skipif(not IKEA.is_dir(), reason=f"{IKEA} is absent")


def alone(model: str, name: str) -> tuple[Assembly, Assembly]:
    """(the one-part assembly far above the floor, the model as loaded)."""
    assembly = load_assembly(IKEA / model, units="m")
    part = assembly.part(name)
    T = part.T_world_part.copy()
    T[2, 3] += 10.0
    solo = Assembly(assembly.name, assembly.source, (replace(part, T_world_part=T),), np.eye(4),
                    assembly.units)  # fmt: skip
    return solo, assembly


def collides(part_mesh, tool: ParallelJawTool, grasp: Grasp, opening: float, pads: bool) -> bool:
    """Whether the tool at ``opening`` (pads too when ``pads``) meets the part's mesh."""
    model = bvh(part_mesh)
    T_part_flange = grasp.T_part_tcp @ np.linalg.inv(tool.T_flange_tcp)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    for s in tool.with_opening(opening).collision_shapes():
        if "pad" in s.name and not pads:
            continue
        box = coal.Box(*(2.0 * np.asarray(s.half_extents_m)))
        res.clear()
        T = T_part_flange @ s.T_flange_shape
        if coal.collide(model, coal.Transform3s(), box, transform3s(T), req, res):
            return True
    return False


def assert_free(part, tool: ParallelJawTool, grasps) -> None:
    assert grasps
    for c in grasps[:12]:
        g = c.grasp
        assert not collides(part.mesh, tool, g, tool.approach_width_m(g.width_m), pads=True)
        assert not collides(part.mesh, tool, g, g.width_m, pads=False)


def test_a_thin_back_panel_is_gripped_at_its_edge_with_the_palm_clear() -> None:
    # Billy's back: 3.6 mm hardboard, 397 × 452 mm. Gripped across its thickness
    # mid-panel, the palm would be in the panel; near the edge behind the pads it is not.
    solo, _ = alone("bookcase_billy_0190", "5_part5")
    part = solo.parts[0]
    for tool in (ROBOTIQ_2F85, ROBOTIQ_2F140):
        grasps = antipodal_candidates(part, solo, tool, present=())
        assert_free(part, tool, grasps)
        assert all(abs(c.grasp.width_m - 0.0036) < 5e-4 for c in grasps[:12])
        # The edge lies behind the pads, within the palm's reach, for every grasp.
        for c in grasps[:12]:
            T = c.grasp.T_part_tcp
            behind = part.mesh.ray.intersects_location([T[:3, 3]], [-T[:3, 2]])[0]
            gap = float(np.min(np.linalg.norm(behind - T[:3, 3], axis=1)))
            assert 0.5 * tool.pad_length_m <= gap < tool.length_m - tool.palm_depth_m


def test_a_tube_is_paired_across_its_outer_walls_and_kept_only_where_square() -> None:
    # Dockstra's tapered leg tube: 1.6 mm walls, up to 53 mm across. Its first exits
    # are the walls; the last ones pair the outer faces across the bore. A grasp is
    # kept only where the pads, closing from outside over their faces, meet faces
    # square (the simulator's pick check): where the tube tapers they do not, nor
    # does a flat pad inside the tube's bore. It tapers along its whole length: no
    # two outer faces are parallel, and a refusal says so.

    solo, _ = alone("table_dockstra_0279", "1_part1")
    part = solo.parts[0]
    _, _, width = antipodal_pairs(part.mesh, 600, 0, 0.95)
    assert np.count_nonzero((width > 0.02) & (width <= ROBOTIQ_2F85.max_width_m)) >= 10
    grasps = antipodal_candidates(part, solo, ROBOTIQ_2F85, present=())
    if grasps:
        assert_free(part, ROBOTIQ_2F85, grasps)
        frames = np.array([c.grasp.T_part_tcp for c in grasps])
        widths = np.array([c.grasp.width_m for c in grasps])
        assert pad_patches(part.mesh, ROBOTIQ_2F85, frames, widths)[0].all()
    else:
        why, proven = explain_no_antipodal_proof(part, solo, ROBOTIQ_2F85, present=())
        assert "off square where the pads close" in why and not proven


def test_a_refusal_from_a_finite_sample_of_grasps_is_exit_3_and_a_payload_is_exit_2() -> None:
    # LACK's 4.2 kg shelf (645 × 240 × 39 mm): the 2F-85 holds its weight, but every
    # grasp sampled either puts the palm in the board or, slid to an edge, lets the
    # board turn in the pads. That is a sample, not a proof. The 2F-140's 2.5 kg
    # payload is a proof.
    solo, _ = alone("table_lack_0825", "4_part4")
    with pytest.raises(BudgetExhausted) as sampled:
        check_graspable(solo, PlanConfig(tools=(("A", "2f85"), ("B", "2f85"))))
    text = str(sampled.value)
    assert sampled.value.part == "4_part4"
    assert "grasps tried" in text and "not proven" in text
    assert re.search(r"of the \d+ slid out to an edge", text)
    with pytest.raises(NoPlanPossible, match=r"4\.2 kg.*2\.5 kg payload") as proven:
        check_graspable(solo, PlanConfig(tools=(("A", "2f140"), ("B", "2f140"))))
    assert proven.value.part == "4_part4"
    why, proven = explain_no_antipodal_proof(solo.parts[0], solo, ROBOTIQ_2F85, present=())
    assert why and not proven


def _bar() -> Assembly:
    """A 30 × 40 × 300 mm bar lying along x, as a one-part assembly."""
    import trimesh

    mesh = trimesh.creation.box(extents=(0.3, 0.03, 0.04))
    part = build_part("bar", "bar.stl", mesh, Tolerances())
    return Assembly("bar", Path("bar"), (part,), np.eye(4), "m")


def _jaw_grasp(tilt_deg: float, z_mm: float = 0.0) -> Grasp:
    """Across the bar's 30 mm (y), the approach tilted ``tilt_deg`` from −z about y."""
    a = math.radians(tilt_deg)
    x = np.array([0.0, 1.0, 0.0])
    z = np.array([math.sin(a), 0.0, -math.cos(a)])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = [0.0, 0.0, z_mm * 1e-3]
    return Grasp(T, -1, 0.03)


def test_a_slanted_jaw_grasp_stages_the_part_on_a_flat_side() -> None:
    part = _bar().parts[0]
    # Approach 50° off the bar's top: pointing it straight down stands the bar on an edge.
    R = tool_resting_rotation(part, _jaw_grasp(50.0, z_mm=5.0), ROBOTIQ_2F85)
    assert support_of(part, R) >= 0.005
    assert abs((R @ [0.0, 1.0, 0.0])[2]) < 1e-9  # the grasp axis level
    approach = R @ _jaw_grasp(50.0, z_mm=5.0).T_part_tcp[:3, 2]
    assert math.degrees(math.acos(-approach[2])) == pytest.approx(50.0, abs=1e-6)


def test_jaws_whose_fingertips_would_go_into_the_floor_are_refused_with_numbers() -> None:
    # Grasped 15 mm below the bar's middle, straight down: lying, the pads' tips
    # (18 mm below the TCP) would be 13 mm under the floor; no flat side helps.
    part = _bar().parts[0]
    with pytest.raises(NoPlanPossible, match=r"fingers would reach \d+ mm into the floor") as err:
        tool_resting_rotation(part, _jaw_grasp(0.0, z_mm=-15.0), ROBOTIQ_2F85)
    assert err.value.part == "bar"


def test_jaw_grasps_meet_the_faces_square_where_the_pads_close() -> None:
    # LACK TV unit's 30 × 61 mm part has a screw bore along its middle: a ray from the
    # TCP meets the bore's wall at 57°, but the pads, closing from outside, meet the
    # outer faces square. Every grasp kept meets faces square where its pads close,
    # over their faces (a grasp by the fingertips has its TCP beyond the part).

    solo, _ = alone("tvunit_lack_0829", "1_part1")
    part = solo.parts[0]
    grasps = antipodal_candidates(part, solo, ROBOTIQ_2F85, present=())
    assert_free(part, ROBOTIQ_2F85, grasps)
    frames = np.array([c.grasp.T_part_tcp for c in grasps])
    widths = np.array([c.grasp.width_m for c in grasps])
    assert pad_patches(part.mesh, ROBOTIQ_2F85, frames, widths)[0].all()
