"""The pieces of a MuJoCo scene's XML: what each geom belongs to (``Entity``), the parts
as free bodies of convex pieces, the cell's fixed boxes and meshes; the builder that
names every geom ``g<k>`` after its entity."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan.robot.link_shapes import LinkShape
from furniplan.robot.workcell import MeshObstacle
from furniplan.sim.arm_body import TOOL_LINK
from furniplan.sim.pose_attrs import fmt, pose_attrs

if TYPE_CHECKING:
    import trimesh


@dataclass(frozen=True)
class Entity:
    """What a geom belongs to: the floor, an arm's link (0 base, 1..6, 7 tool,
    -1 pedestal), a part, or a fixed obstacle of the cell (its name in ``part``)."""

    kind: str  # "floor" | "arm" | "part" | "obstacle"
    arm: str | None = None
    link: int | None = None
    part: str | None = None
    tool: str | None = None  # of an arm's tool geom, when the arm carries several: its spec

    @property
    def label(self) -> str:
        if self.kind == "floor":
            return "floor"
        if self.kind == "obstacle":
            return f"obstacle {self.part!r}"
        if self.kind == "part":
            return f"part {self.part!r}"
        names = {0: "base", -1: "pedestal", TOOL_LINK: "tool"}
        return f"arm {self.arm} " + names.get(self.link or 0, f"link {self.link}")


@dataclass(frozen=True, eq=False)
class PartBody:
    """A part in the scene. pieces: convex meshes in the part frame;
    T_world_part: (4, 4) its pose when the model is built."""

    name: str
    pieces: tuple[trimesh.Trimesh, ...]
    T_world_part: NDArray[np.float64]


def box_xml(b: SceneBuilder, name: str, shape: LinkShape, rgba: str) -> str:
    """A fixed box of the cell, a geom of the world."""
    assert shape.half_extents is not None
    size = " ".join(f"{float(h):.6g}" for h in shape.half_extents)
    where = pose_attrs(shape.T_link_shape)
    entity = Entity("obstacle", part=name)
    return f'<geom type="box" size="{size}" {where} {b.name(entity, shape)} rgba="{rgba}"/>'


class SceneBuilder:
    def __init__(self, mesh_dir: str | None = None, density_kg_m3: float = 700.0) -> None:
        self.entities: list[Entity] = []
        self.density_kg_m3 = density_kg_m3
        self.assets: list[str] = []
        self.excludes: list[tuple[str, str]] = []
        self.mesh_dir = mesh_dir
        self.files: dict[str, bytes] = {}
        self.shapes: list[LinkShape | None] = []

    def name(self, entity: Entity, shape: LinkShape | None = None) -> str:
        """A geom's name attribute; geom ``g<k>`` belongs to ``entities[k]``."""
        self.entities.append(entity)
        self.shapes.append(shape)
        return f'name="g{len(self.entities) - 1}"'

    def namer(self, arm: str):  # type: ignore[no-untyped-def]
        """``arm_body``'s namer for the geoms of ``arm``."""
        return lambda link, shape, tool=None: self.name(Entity("arm", arm, link, tool=tool), shape)

    def part(self, k: int, part: PartBody) -> str:
        ent = Entity("part", part=part.name)
        out = [f'<body name="part{k}" {pose_attrs(part.T_world_part)}>']
        out.append(f'<freejoint name="part{k}_free"/>')
        for j, piece in enumerate(part.pieces):
            mesh = f"part{k}_{j}"
            self.mesh_asset(mesh, piece)
            out.append(
                f'<geom type="mesh" mesh="{mesh}" {self.name(ent)} '
                f'density="{self.density_kg_m3:g}" rgba="0.8 0.6 0.4 1"/>'
            )
        out.append("</body>")
        return "\n".join(out)

    def mesh_asset(self, mesh: str, piece: trimesh.Trimesh) -> None:
        """The asset ``mesh`` of a convex piece: in the XML, or a binary STL file."""
        if self.mesh_dir is None:
            self.assets.append(
                f'<mesh name="{mesh}" vertex="{fmt(piece.vertices)}" '
                f'face="{" ".join(str(int(i)) for i in piece.faces.ravel())}" '
                'inertia="convex"/>'
            )
            return
        path = f"{self.mesh_dir}/{mesh}.stl"
        stl = piece.export(file_type="stl")
        assert isinstance(stl, bytes)  # binary STL
        self.files[path] = stl
        self.assets.append(f'<mesh name="{mesh}" file="{path}" inertia="convex"/>')


def mesh_obstacle_xml(b: SceneBuilder, k: int, obstacle: MeshObstacle, rgba: str) -> str:
    """A fixed mesh of the cell: its convex pieces (as the parts get theirs), geoms of
    one static body at the mesh's pose; MuJoCo collides each piece as itself."""
    import trimesh

    from furniplan.sim.convex import convex_pieces

    mesh = trimesh.Trimesh(obstacle.vertices_m, obstacle.faces, process=False)
    out = [f'<body name="obstacle_mesh{k}" {pose_attrs(obstacle.T_world_mesh)}>']
    entity = Entity("obstacle", part=obstacle.name)
    for j, piece in enumerate(convex_pieces(mesh).pieces):
        name = f"obstacle{k}_{j}"
        b.mesh_asset(name, piece)
        out.append(f'<geom type="mesh" mesh="{name}" {b.name(entity)} rgba="{rgba}"/>')
    out.append("</body>")
    return "\n".join(out)
