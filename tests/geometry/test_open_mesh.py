"""Open meshes on purpose: the loader closes small holes, makes a part that stays open
a shell of stated thickness (never its hull), names its holes, and every check, the
planner's and the validator's, collides the part as that one closed surface."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_sim import box, translate
from test_validate_exact import arch, block_under_arch, open_part

from furniplan.blueprint import load_assembly
from furniplan.config import Tolerances
from furniplan.geometry import Assembly, CollisionWorld, Part, build_part, winding_numbers
from furniplan.sim import validate_plan

REPO = Path(__file__).resolve().parents[2]


def sphere_with_a_small_hole() -> trimesh.Trimesh:
    """A 100 mm ball with the triangles round one vertex taken out: a bent hole about
    15 mm across (the flat-hole filler leaves it)."""
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    around = np.flatnonzero((ball.faces == 0).any(axis=1))
    return trimesh.Trimesh(ball.vertices, np.delete(ball.faces, around, axis=0))


def test_a_small_bent_hole_is_closed_and_the_volume_kept() -> None:
    mesh = sphere_with_a_small_hole()
    assert not mesh.is_watertight
    part = build_part("ball", "ball.stl", mesh, Tolerances())
    assert part.watertight and part.volume_method == "repaired mesh"
    assert [h.closed for h in part.holes] == ["fan"]
    assert part.holes[0].edges >= 5 and part.holes[0].span_m < Tolerances().open_hole_m
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    assert part.volume_m3 == pytest.approx(ball.volume, rel=1e-3)


def test_a_part_that_stays_open_is_a_shell_not_its_hull() -> None:
    mesh = arch().apply_translation((0.0, 0.0, 0.15))
    tol = Tolerances()
    part = build_part("arch", "arch.stl", mesh, tol)
    assert part.watertight and part.volume_method == "shell"
    assert part.holes and all(h.closed == "shell" for h in part.holes)
    assert sum(h.edges for h in part.holes) == len(
        trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    )
    # The shell is the surface and a copy of it 4 mm in: its volume about area x 4 mm,
    # nowhere near the hull's, which fills the space under the arch.
    area = mesh.area
    assert part.volume_m3 == pytest.approx(area * tol.open_shell_m, rel=0.1)
    assert part.volume_m3 < 0.2 * mesh.convex_hull.volume
    # The space under the arch stays free; the file's surface is the shell's outside.
    world = part.world_mesh
    under = np.array([[0.0, 0.0, 0.2], [0.05, 0.0, 0.16]])
    assert (winding_numbers(under, world.triangles) < 0.5).all()
    assert np.abs(world.nearest.signed_distance(mesh.vertices)).max() < 1e-6


def test_loading_names_each_open_part_with_its_holes_and_inspect_lists_them(tmp_path) -> None:
    folder = tmp_path / "open"
    folder.mkdir()
    # Millimetres: an arch on a 300 mm slab, and a ball with a small hole beside it.
    arch().apply_translation((0.0, 0.0, 0.02)).apply_scale(1e3).export(folder / "arch.stl")
    trimesh.creation.box((300, 300, 20)).apply_translation((0, 0, 10)).export(folder / "slab.stl")
    sphere_with_a_small_hole().apply_scale(1e3).apply_translation((200, 0, 70)).export(
        folder / "ball.stl"
    )
    asm = load_assembly(folder, units="mm")
    said = [w for w in asm.warnings if "not watertight" in w]
    arch_note = next(w for w in said if "'arch'" in w)
    holes = asm.part("arch").holes
    assert f"stays open at {len(holes)} hole(s), {sum(h.edges for h in holes)} open edges" in (
        arch_note
    )
    assert "it collides as a shell" in arch_note and "4 mm inwards" in arch_note
    assert " across" in arch_note and "around (" in arch_note
    assert "1 small hole(s) closed" in next(w for w in said if "'ball'" in w)

    r = subprocess.run(
        [sys.executable, "-m", "furniplan.cli", "inspect", str(folder), "--units", "mm",
         "--json"],
        capture_output=True, text=True, timeout=300, cwd=REPO,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    parts = {p["name"]: p for p in json.loads(r.stdout)["parts"]}
    assert parts["slab"]["open_holes"] == []
    assert [h["closed"] for h in parts["ball"]["open_holes"]] == ["fan"]
    listed = parts["arch"]["open_holes"]
    assert listed and all(h["closed"] == "shell" and h["edges"] > 0 for h in listed)
    assert max(h["span_mm"] for h in listed) > 200
    shown = subprocess.run(
        [sys.executable, "-m", "furniplan.cli", "inspect", str(folder), "--units", "mm"],
        capture_output=True, text=True, timeout=300, cwd=REPO, env={**os.environ, "COLUMNS": "250"},
    )  # fmt: skip
    assert "open: shell" in shown.stdout and "1 filled" in shown.stdout


def arch_with_a_fin() -> trimesh.Trimesh:
    """The arch with one more triangle on an edge inside its outer surface: that edge has
    three triangles, so the surface is not a manifold and no shell can be made of it."""
    mesh = arch()
    a, b = mesh.faces[5][:2]
    tip = [[mesh.vertices[a][0], 0.0, 0.05]]
    fin = [[a, b, len(mesh.vertices)]]
    return trimesh.Trimesh(np.vstack([mesh.vertices, tip]), np.vstack([mesh.faces, fin]),
                           process=False)  # fmt: skip


def test_a_surface_that_is_not_a_manifold_collides_as_its_hull_and_says_so(tmp_path) -> None:
    part = build_part("fin", "fin.stl", arch_with_a_fin(), Tolerances())
    # The hull is the part's one closed shape: the planner and the validator use it alike.
    assert part.volume_method == "convex hull" and part.watertight
    assert part.mesh.is_convex
    assert part.holes and all(h.closed == "non-manifold" for h in part.holes)
    folder = tmp_path / "fin"
    folder.mkdir()
    arch_with_a_fin().apply_translation((0.0, 0.0, 0.01)).export(folder / "fin.stl")
    note = next(w for w in load_assembly(folder, units="m").warnings if "'fin'" in w)
    assert "is not a manifold" in note and "collides as its convex hull" in note
    assert "may fill space the part does not" in note and "open edges" in note


def _probe_world(part: Part) -> tuple[Assembly, CollisionWorld]:
    probe = box("probe", (0.0015, 0.0015, 0.0015), (0.0, 0.0, 0.0))
    asm = Assembly("arch", "test", (part, probe), np.eye(4), "m")
    return asm, CollisionWorld(asm)


def test_the_planner_collides_an_open_part_as_its_shell() -> None:
    """A small cube under the arch is free; one within its wall, 2 mm behind the inner
    surface at the open end, collides (the open surface alone never meets it). The hull
    the planner took before filled the space under the arch."""
    mesh = arch().apply_translation((0.0, 0.0, 0.15))
    under = translate([0.0, 0.0, 0.2])
    in_wall = translate([0.095, 0.0, 0.15 + 0.122])
    _, world = _probe_world(build_part("arch", "arch.stl", mesh, Tolerances()))
    assert not world.penetrates("probe", under, ["arch"])
    assert world.penetrates("probe", in_wall, ["arch"])
    _, before = _probe_world(open_part("arch", arch(), np.array([0.0, 0.0, 0.15])))
    assert before.penetrates("probe", under, ["arch"]), "the hull fills the space under it"


@pytest.mark.slow  # CoACD's pieces of the shell: about a minute on first use
def test_the_validator_collides_an_open_part_as_its_shell_as_the_planner_does() -> None:
    """Arm A slides a block in under the arch. MuJoCo and the confirmation on the real
    mesh see the shell, not a hull: the clean plan passes. A path whose block clips the
    arch's open end (between its two surfaces, where the open mesh has nothing to
    meet) fails, and so does one driven through the shell."""
    for approach, clean in (
        ((0.16, 0.0, 0.0), True),
        ((0.14, 0.0, 0.0), False),
        ((0.14, 0.0, 0.12), False),
    ):
        plan, asm = block_under_arch(approach)
        shell = build_part("arch", "arch.stl", asm.part("arch").world_mesh, Tolerances())
        assert shell.volume_method == "shell"
        first = replace(plan.steps[0], T_world_staged=shell.T_world_part)
        plan = replace(plan, steps=(first, *plan.steps[1:]))
        asm = replace(asm, parts=(shell, asm.part("block")))
        report = validate_plan(plan, asm)
        assert report.ok is clean, report.summary()
        if not clean:
            assert any("part 'arch'" in (c.body_a, c.body_b) for c in report.collisions)


def test_the_warning_names_the_three_widest_holes_and_counts_the_rest(tmp_path) -> None:
    """The arch cut by two strips out of its outer surface and one out of its inner one:
    five open sheets, each a hole too wide to fill."""
    mesh = arch()
    n = 24
    cut = [2 * k + i for k in (6, 12) for i in (0, 1)] + [2 * n + 24, 2 * n + 25]
    mesh.update_faces(np.setdiff1d(np.arange(len(mesh.faces)), cut))
    mesh.remove_unreferenced_vertices()
    folder = tmp_path / "cut"
    folder.mkdir()
    mesh.apply_translation((0.0, 0.0, 0.01)).export(folder / "cut.stl")
    asm = load_assembly(folder, units="m")
    holes = asm.part("cut").holes
    assert len(holes) == 5 and all(h.closed == "shell" for h in holes)
    note = next(w for w in asm.warnings if "'cut'" in w)
    assert "stays open at 5 hole(s)" in note and "and 2 more" in note
    assert note.count(" across") == 3
