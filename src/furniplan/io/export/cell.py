"""The plan's cell with its part meshes: what the URScript header and the MJCF scene need.

The meshes are the plan's ``parts[].source`` (the blueprint it was planned
from), or ``blueprint`` when the files have moved. Each part collides as its
convex pieces, as in ``furniplan validate``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import trimesh

from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly
from furniplan.io.export.sampler import ArmSamples
from furniplan.io.export.source import PlanSource
from furniplan.output.frame import assembly_in_plan_frame
from furniplan.sim.arm_body import TOOL_LINK
from furniplan.sim.arms import URGeometry, plan_geometry
from furniplan.sim.cell import Cell
from furniplan.sim.convex import convex_pieces
from furniplan.sim.mjcf import Entity

CLEARANCE_HORIZON_M = 0.05  # distances beyond this are not looked for


@dataclass(frozen=True, eq=False)
class CellModel:
    """assembly: in the plan's frame; pieces: part → convex meshes in its frame."""

    assembly: Assembly
    geometry: URGeometry
    pieces: dict[str, tuple[trimesh.Trimesh, ...]]


def load_cell(
    source: PlanSource, blueprint: Path | None = None, assembly: Assembly | None = None
) -> CellModel:
    """The cell of ``source``; ``assembly`` (as loaded) skips reading the meshes."""
    plan = source.plan
    if assembly is None:
        if source.path is None:
            raise BlueprintError(
                f"plan {plan.assembly!r}: this export needs the part meshes; "
                "pass the assembly or the plan file's path"
            )
        from furniplan.io.plan_files import load_plan_and_assembly

        _, assembly = load_plan_and_assembly(source.path, blueprint)
    assembly = assembly_in_plan_frame(assembly, plan)
    geometry = plan_geometry(plan)
    return CellModel(
        assembly, geometry, {p.name: convex_pieces(p.mesh).pieces for p in assembly.parts}
    )


def _counts(a: Entity, b: Entity) -> bool:
    """Whether a pair's distance is clearance: an arm's link against the other arm,
    the floor or a part; the tool against the other arm or the floor. Parts meet
    parts and cups meet parts by design; an arm's own links run close by design."""
    if a.kind != "arm":
        a, b = b, a
    if a.kind != "arm":
        return False
    if b.kind == "arm":
        return a.arm != b.arm
    if b.kind == "floor":
        return (a.link or 0) > 0
    if b.kind == "obstacle":
        return True
    return a.link != TOOL_LINK


def smallest_clearance(
    source: PlanSource, cell: CellModel, samples: tuple[ArmSamples, ...]
) -> tuple[float, str]:
    """(metres, between what) the smallest clearance at the samples' times, capped at
    CLEARANCE_HORIZON_M (see ``_counts``)."""
    plan = source.plan
    placed = {s.part for s in plan.steps}
    parts = [p for p in cell.assembly.parts if p.name in placed]
    sim = Cell(plan, parts, cell.geometry, cell.pieces, margin_m=CLEARANCE_HORIZON_M)
    best, where = CLEARANCE_HORIZON_M, "nothing nearer"
    d = sim.scene.data
    for t in samples[0].times:
        sim.set_time(float(t))
        for k in range(d.ncon):
            dist = float(d.contact.dist[k])
            if dist >= best:
                continue
            g1, g2 = d.contact.geom[k]
            e1, e2 = sim.scene.geom_entity[g1], sim.scene.geom_entity[g2]
            if _counts(e1, e2):
                best, where = dist, f"{e1.label} and {e2.label} at {float(t):.2f} s"
    return best, where
