"""The validation scene as a standalone MJCF: floor, pedestals, both arms with their
tools (parallel jaws with their fingers on slide joints ``<arm>_fl``, ``<arm>_fr``;
an arm that changes tools with every tool it carries, all but its first switched
off: no contacts, hidden), and the parts at their staging poses, each part's convex
pieces as STL files under ``meshes/``.

Load it with ``mujoco.MjModel.from_xml_path``. The arms' hinges are
``<arm>_j0`` … ``<arm>_j5``, the UR joints in controller order (the CSV's
columns); parts are free bodies ``part<k>``. It is a kinematic scene, as
``furniplan validate`` replays it: set the joints from the CSV and a held
part's pose from the tool (``<arm>_tcp`` site), then run ``mj_kinematics`` and
``mj_collision``; stepping the physics lets the free parts fall. An arm that
changes tools carries each on its flange; the XML's opening comment names each
tool's geoms and TCP site, and the CSV's ``tool`` column the one on at each sample.
"""

from __future__ import annotations

from furniplan.io.export.cell import CellModel
from furniplan.io.export.source import PlanSource
from furniplan.sim.arms import plan_table
from furniplan.sim.mjcf import PartBody, Scene, SceneOptions, build_scene

MESH_DIR = "meshes"


def mjcf_files(source: PlanSource, cell: CellModel) -> dict[str, str | bytes]:
    """relative path → content: ``scene.xml`` and its mesh files."""
    plan = source.plan
    staged = {s.part: s.T_world_staged for s in plan.steps}
    parts = [
        PartBody(p.name, cell.pieces[p.name], staged[p.name])
        for p in cell.assembly.parts
        if p.name in staged
    ]
    table = plan_table(plan)
    scene = build_scene(
        plan.T_world_base,
        cell.geometry,
        parts,
        options=SceneOptions(mesh_dir=MESH_DIR, table=table, density_kg_m3=plan.density_kg_m3),
    )
    names = ", ".join(f"part{k} = {p.name}" for k, p in enumerate(parts))
    models = ", ".join(f"{a} {cell.geometry.model_of(a).upper()}" for a in plan.T_world_base)
    comment = (
        f"<!-- furniplan scene of plan {source.name!r}: metres, z up, the plan's world frame. "
        f"Arms: {models}. "
        + ("" if table is None else f"The table's top is z = 0, the floor z = {-table[0]:g}. ")
        + f"Parts at their staging poses: {names}. Arm joints <arm>_j0..5 are the UR joints "
        "in controller order (arm_<arm>.csv). Kinematic: pose it, do not step it."
        + _tools_note(scene)
        + " -->"
    )
    head, _, rest = scene.xml.partition("\n")
    return {"scene.xml": f"{head}\n{comment}\n{rest}\n", **scene.assets}


def _tools_note(scene: Scene) -> str:
    """What the comment says of each arm carrying several tools: each tool's TCP site
    and geoms, and how the CSV's ``tool`` column switches them."""
    m, notes = scene.model, []
    for arm, tools in scene.tool_geoms.items():
        items = [
            f"{spec} (TCP site {m.site(scene.tool_sites[arm][spec]).name}, geoms "
            f"{' '.join(m.geom(g).name for g in geoms)})"
            for spec, geoms in tools.items()
        ]
        notes.append(f" Arm {arm} carries {len(items)} tools, {', '.join(items)}; the first on.")
    if not notes:
        return ""
    return "".join(notes) + (
        " The tool on at each sample is the CSV's tool column: its geoms collide and show, "
        "the others' have contype, conaffinity and alpha 0; a held part follows its TCP site."
    )
