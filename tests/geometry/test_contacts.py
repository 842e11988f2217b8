"""analyse_contacts on real trimesh solids and on the IKEA models."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_in_place, box

from furniplan.config import Tolerances
from furniplan.geometry import ContactGraph, analyse_contacts

IKEA = Path(__file__).resolve().parents[3] / "shared" / "data" / "ikea-dev"
TOL = Tolerances()


assembly = assembly_in_place


def graph(meshes: dict[str, trimesh.Trimesh]) -> ContactGraph:
    return analyse_contacts(assembly(meshes))


def test_shared_face_normal_and_area() -> None:
    g = graph(
        {"a": box((0.3, 0.1, 0.2), (-0.15, 0, 0.1)), "b": box((0.2, 0.1, 0.2), (0.1, 0, 0.1))}
    )
    c = g.contact("b", "a")
    assert c is not None and (c.a, c.b) == ("a", "b")
    assert c.gap_m == pytest.approx(0.0, abs=1e-9) and c.overlap_m == 0.0
    assert c.area_m2 == pytest.approx(0.02, rel=1e-6)
    assert np.allclose(c.normal, [1, 0, 0], atol=1e-9)
    assert g.warnings == ()
    # Half the face shared when b slides 5 cm along y; normal still from a to b.
    g = graph(
        {"a": box((0.3, 0.1, 0.2), (-0.15, 0, 0.1)), "b": box((0.2, 0.1, 0.2), (0.1, 0.05, 0.1))}
    )
    c = g.contact("a", "b")
    assert c is not None and c.area_m2 == pytest.approx(0.01, rel=1e-6)
    # Swapped names: the normal still points from the first name to the second.
    g = graph(
        {"b": box((0.3, 0.1, 0.2), (-0.15, 0, 0.1)), "a": box((0.2, 0.1, 0.2), (0.1, 0, 0.1))}
    )
    c = g.contact("a", "b")
    assert c is not None and np.allclose(c.normal, [-1, 0, 0], atol=1e-9)


def test_small_gap_touches_large_gap_does_not() -> None:
    # 18 mm panels: tolerance max(1 mm, 5 % of 18 mm) = 1 mm.
    def pair(gap: float) -> ContactGraph:
        return graph(
            {
                "a": box((0.018, 0.4, 0.6), (-0.009, 0, 0.3)),
                "b": box((0.018, 0.4, 0.6), (0.009 + gap, 0, 0.3)),
            }
        )

    near = pair(0.0005)
    c = near.contact("a", "b")
    assert c is not None
    assert c.gap_m == pytest.approx(0.0005, abs=1e-9)
    assert c.area_m2 == pytest.approx(0.24, rel=1e-6)
    assert np.allclose(c.normal, [1, 0, 0], atol=1e-9)
    far = pair(0.0015)
    assert not far.touching("a", "b") and far.contacts == ()
    assert "'a' touches no other part" in far.warnings
    assert "'b' touches no other part" in far.warnings
    assert any("falls apart into 2 groups" in w for w in far.warnings)
    # Thick parts get a larger tolerance: 0.2 m cubes 5 mm apart still touch (5 % = 10 mm).
    cubes = graph({"a": box((0.2,) * 3, (-0.1, 0, 0.1)), "b": box((0.2,) * 3, (0.105, 0, 0.1))})
    assert cubes.touching("a", "b")


def test_overlap_depth_and_warning() -> None:
    g = graph(
        {
            "leg": box((0.04, 0.04, 0.4), (0, 0, 0.2)),
            "top": box((0.3, 0.3, 0.02), (0, 0, 0.4 + 0.01 - 0.003)),
        }
    )
    c = g.contact("leg", "top")
    assert c is not None
    assert c.overlap_m == pytest.approx(0.003, abs=1e-7)
    assert np.allclose(c.normal, [0, 0, 1], atol=1e-9)
    assert c.area_m2 == pytest.approx(0.04 * 0.04, rel=1e-4)
    assert g.warnings == (
        "'leg' and 'top' overlap by 3.0 mm in the model; allowed, never deepened",
    )
    # Below overlap_m it is plain touching, with the face area.
    shallow = graph(
        {
            "leg": box((0.04, 0.04, 0.4), (0, 0, 0.2)),
            "top": box((0.3, 0.3, 0.02), (0, 0, 0.4 + 0.01 - 0.5 * TOL.overlap_m)),
        }
    )
    c = shallow.contact("leg", "top")
    assert c is not None and c.overlap_m == 0.0 and shallow.warnings == ()
    assert c.area_m2 == pytest.approx(0.04 * 0.04, rel=1e-3)


def test_peg_overlap_is_reported() -> None:
    peg = trimesh.creation.cylinder(radius=0.004, height=0.05, sections=32)
    g = graph(
        {
            "block": box((0.1, 0.1, 0.1), (0, 0, 0.05)),
            "peg": peg.apply_translation((0, 0, 0.1 + 0.025 - 0.01)),
        }
    )
    c = g.contact("block", "peg")
    assert c is not None and 0.004 < c.overlap_m <= 0.010
    assert len(g.warnings) == 1 and "'block' and 'peg' overlap by" in g.warnings[0]


def test_part_inside_another_overlaps() -> None:
    g = graph({"big": box((0.3, 0.3, 0.3), (0, 0, 0.15)), "small": box((0.02,) * 3, (0, 0, 0.15))})
    c = g.contact("big", "small")
    assert c is not None and c.gap_m == 0.0 and c.overlap_m == pytest.approx(0.02, abs=1e-7)


def test_graph_queries() -> None:
    """Three boxes in a row and a fourth apart."""
    g = graph(
        {
            "a": box((0.1,) * 3, (0.0, 0, 0.05)),
            "b": box((0.1,) * 3, (0.1, 0, 0.05)),
            "c": box((0.1,) * 3, (0.2, 0, 0.05)),
            "d": box((0.1,) * 3, (0.6, 0, 0.05)),
        }
    )
    assert g.parts == ("a", "b", "c", "d")
    assert g.neighbours("b") == {"a", "c"} and g.neighbours("d") == frozenset()
    assert g.touching("a", "b") and not g.touching("a", "c")
    assert g.is_connected(["a", "b", "c"]) and not g.is_connected(["a", "c"])
    assert not g.is_connected(g.parts) and g.is_connected(["d"]) and g.is_connected([])
    nxg = g.to_networkx()
    assert set(nxg.nodes) == set(g.parts) and nxg.number_of_edges() == 2
    assert nxg.edges["a", "b"]["contact"] is g.contact("a", "b")
    assert "'d' touches no other part" in g.warnings
    assert "the contact graph falls apart into 2 groups: {a, b, c}; {d}" in g.warnings


def test_hundred_part_wall() -> None:
    """A 10 x 10 wall of bricks: 180 face contacts, and 162 along an edge (diagonals)."""
    bricks = {
        f"brick_{r}_{k}": box((0.2, 0.1, 0.05), (0.2 * k, 0.0, 0.025 + 0.05 * r))
        for r in range(10)
        for k in range(10)
    }
    g = graph(bricks)
    faces = [c for c in g.contacts if c.area_m2 > 1e-6]
    assert len(faces) == 180 and len(g.contacts) == 180 + 162 and g.warnings == ()
    diagonal = g.contact("brick_0_0", "brick_1_1")
    assert diagonal is not None and diagonal.area_m2 == pytest.approx(0.0, abs=1e-9)
    assert g.is_connected(g.parts)
    assert nx.is_connected(g.to_networkx())
    beside = g.contact("brick_0_0", "brick_0_1")
    above = g.contact("brick_0_0", "brick_1_0")
    assert beside is not None and beside.area_m2 == pytest.approx(0.1 * 0.05, rel=1e-6)
    assert above is not None and above.area_m2 == pytest.approx(0.2 * 0.1, rel=1e-6)


def _ikea_models() -> list[Path]:
    return sorted(p for p in IKEA.iterdir() if p.is_dir()) if IKEA.is_dir() else []


@pytest.mark.skipif(not IKEA.is_dir(), reason="IKEA data not present")
@pytest.mark.parametrize("folder", _ikea_models(), ids=lambda p: p.name)
def test_ikea_contact_graph(folder: Path) -> None:
    from furniplan.blueprint import load_assembly

    asm = load_assembly(folder, units="m")
    g = analyse_contacts(asm)
    assert g.parts == asm.names
    assert g.is_connected(g.parts) or any("falls apart" in w for w in g.warnings)
    for name in g.parts:
        assert g.neighbours(name) or f"{name!r} touches no other part" in g.warnings
    for c in g.contacts:
        assert c.a < c.b and c.gap_m >= 0.0 and c.overlap_m >= 0.0 and c.area_m2 >= 0.0
        assert np.linalg.norm(c.normal) == pytest.approx(1.0)
        if c.overlap_m > 0.0:
            assert c.gap_m == 0.0 and c.overlap_m >= TOL.overlap_m
            assert any(w.startswith(f"{c.a!r} and {c.b!r} overlap by") for w in g.warnings)
