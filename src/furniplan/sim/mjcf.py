"""Build the MuJoCo workcell: floor, pedestals, two UR arms with their tools, parts.

The arms and tools are the planner's collision shapes (``arm_body.py``).

Two variants share one builder:
- kinematic (no ``Frozen``): arm joints are hinges set through qpos, parts are
  free bodies whose qpos the replay writes; nothing is stepped.
- static arms (``Frozen``): each arm is frozen at a configuration as fixed
  geometry, for the gravity check, with welds holding parts to tools or to
  each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from furniplan.robot.link_shapes import LinkShape, obstacle_shape
from furniplan.sim.arm_body import arm_xml, pedestal_xml, tcp_site_name
from furniplan.sim.arms import URGeometry
from furniplan.sim.scene_xml import Entity, PartBody, SceneBuilder, box_xml, mesh_obstacle_xml


@dataclass(frozen=True)
class Weld:
    """Hold two bodies at their relative pose in the built model. Each side is
    ("part", name) or ("tool", arm)."""

    a: tuple[str, str]
    b: tuple[str, str]


@dataclass(frozen=True)
class Frozen:
    """The static variant: arm name → (6,) joint angles each arm is frozen at, the
    welds holding bodies together at their built relative pose, and arm → pads apart
    of its parallel jaws."""

    arm_q: dict[str, NDArray[np.float64]]
    welds: tuple[Weld, ...] = ()
    jaw_widths: dict[str, float] | None = None


@dataclass(frozen=True)
class SceneOptions:
    """How the scene is built.

    margin_m: contacts are reported from this distance apart (0: only overlaps).
    mesh_dir: None to write the part meshes into the XML; else each convex piece
        is a binary STL file ``<mesh_dir>/<name>.stl``, its bytes in ``Scene.assets``.
    table: (height, outline (x_min, y_min, x_max, y_max)) of the table the parts
        stand on, its top at z = 0: the floor then lies ``height`` below (None: the
        floor is z = 0).
    density_kg_m3: the parts' density (the plan's ``--density``; 700, particle board).
    """

    timestep_s: float = 0.002
    friction: float = 0.6
    margin_m: float = 0.0
    mesh_dir: str | None = None
    table: tuple[float, tuple[float, float, float, float]] | None = None
    density_kg_m3: float = 700.0


class Scene:
    """A compiled MuJoCo model and its data, with names for what each geom is.

    geom_entity: (ngeom,) entity per geom; geom_shape: (ngeom,) the planner's shape of
    an arm's geom (None for the floor and parts); arm_qadr: arm → qpos addresses of
    its six joints (kinematic variant); part_qadr: part → qpos address of its
    free joint (7 values: position, quaternion wxyz); tcp_site: arm → site id.
    """

    def __init__(
        self,
        xml: str,
        built: SceneBuilder,
        arms: list[str],
        parts: list[str],
        tools_in_order: dict[str, tuple[str, ...]] | None = None,
    ):
        """``built``: what wrote ``xml``, with each geom's entity and shape and the
        mesh files it names."""
        tools_in_order = tools_in_order or {}
        self.xml = xml
        self.assets = dict(built.files)
        self.model = mujoco.MjModel.from_xml_string(xml, self.assets)
        self.data = mujoco.MjData(self.model)
        m = self.model
        index = [int(m.geom(g).name[1:]) for g in range(m.ngeom)]
        self.geom_entity = [built.entities[k] for k in index]
        self.geom_shape: list[LinkShape | None] = [built.shapes[k] for k in index]
        self.arm_qadr: dict[str, NDArray[np.int_]] = {}
        for arm in arms:
            jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{arm}_j{i}") for i in range(6)]
            if all(j >= 0 for j in jid):
                self.arm_qadr[arm] = np.array([m.jnt_qposadr[j] for j in jid])
        # A slice where the six are consecutive (hinges in a chain): set at every sample.
        self._arm_q: dict[str, slice | NDArray[np.int_]] = {
            a: slice(int(adr[0]), int(adr[0]) + 6) if np.all(np.diff(adr) == 1) else adr
            for a, adr in self.arm_qadr.items()
        }
        self.part_qadr: dict[str, int] = {}
        self.part_body: dict[str, int] = {}
        for k, name in enumerate(parts):
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"part{k}")
            self.part_body[name] = bid
            if m.body_jntnum[bid] > 0:
                self.part_qadr[name] = int(m.jnt_qposadr[m.body_jntadr[bid]])
        self.tcp_site = {
            a: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{a}_tcp") for a in arms
        }
        # Parallel jaws: the two finger slides, each opened by half the width.
        self.jaw_qadr: dict[str, NDArray[np.int_]] = {}
        for arm in arms:
            jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{arm}_f{s}") for s in "lr"]
            if all(j >= 0 for j in jid):
                self.jaw_qadr[arm] = np.array([m.jnt_qposadr[j] for j in jid])
        self.flange_site = {
            a: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{a}_flange") for a in arms
        }
        # Arms carrying several tools (a plan with tool changes): each tool's geoms and
        # TCP site, all on the flange; ``set_tool`` switches off the geoms of those not on.
        self.tool_geoms: dict[str, dict[str, list[int]]] = {}
        for g, e in enumerate(self.geom_entity):
            if e.kind == "arm" and e.tool is not None and e.arm is not None:
                self.tool_geoms.setdefault(e.arm, {}).setdefault(e.tool, []).append(g)
        self.tool_sites: dict[str, dict[str, int]] = {}
        for arm in self.tool_geoms:
            for k, spec in enumerate(tools_in_order.get(arm, ())):
                site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tcp_site_name(arm, k))
                self.tool_sites.setdefault(arm, {})[spec] = site
        # How each tool's geoms are when on (the XML writes those not on at the start off).
        self._contype = m.geom_contype.copy()
        self._conaffinity = m.geom_conaffinity.copy()
        self._alpha = m.geom_rgba[:, 3].copy()
        for geoms in (g for tools in self.tool_geoms.values() for g in tools.values()):
            self._contype[geoms], self._conaffinity[geoms], self._alpha[geoms] = 1, 1, 1.0
        self.tool_on: dict[str, str] = {}
        for arm, order in tools_in_order.items():
            if order:
                self.set_tool(arm, order[0])

    def set_tool(self, arm: str, spec: str) -> None:
        """Mount tool ``spec`` on ``arm`` (of the several it carries): its geoms collide
        and show, the others' neither; its TCP site is the arm's. A no-op for an arm
        with one tool."""
        tools = self.tool_geoms.get(arm)
        if not tools or self.tool_on.get(arm) == spec:
            return
        m = self.model
        for other, geoms in tools.items():
            on = other == spec
            for g in geoms:
                m.geom_contype[g] = self._contype[g] if on else 0
                m.geom_conaffinity[g] = self._conaffinity[g] if on else 0
                m.geom_rgba[g, 3] = self._alpha[g] if on else 0.0
        self.tcp_site[arm] = self.tool_sites[arm][spec]
        self.tool_on[arm] = spec

    def site_pose(self, site: int) -> NDArray[np.float64]:
        """(4, 4) world pose of a site after the last forward pass."""
        T = np.empty((4, 4))
        T[3] = _LAST_ROW
        T[:3, :3] = self.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[site]
        return T

    def tcp_pose(self, arm: str) -> NDArray[np.float64]:
        return self.site_pose(self.tcp_site[arm])

    def set_arm(self, arm: str, q: NDArray[np.float64]) -> None:
        self.data.qpos[self._arm_q[arm]] = q

    def set_jaws(self, arm: str, width_m: float) -> None:
        """Open arm ``arm``'s jaws (if it has them) so the pads are ``width_m`` apart."""
        if arm in self.jaw_qadr:
            self.data.qpos[self.jaw_qadr[arm]] = 0.5 * width_m

    def set_part(self, part: str, T_world_part: NDArray[np.float64]) -> None:
        adr = self.part_qadr[part]
        qpos = self.data.qpos
        qpos[adr : adr + 3] = T_world_part[:3, 3]
        quat = qpos[adr + 3 : adr + 7]  # a view: written in place, as ``mat_to_quat`` makes it
        quat[:] = 0.0
        mujoco.mju_mat2Quat(quat, T_world_part[:3, :3].flatten())

    def part_pose(self, part: str) -> NDArray[np.float64]:
        bid = self.part_body[part]
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[bid].reshape(3, 3)
        T[:3, 3] = self.data.xpos[bid]
        return T

    def kinematics(self) -> None:
        """Poses and contacts for the current qpos (no dynamics)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)


_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def build_scene(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    parts: list[PartBody],
    frozen: Frozen | None = None,
    options: SceneOptions = SceneOptions(),  # noqa: B008 - frozen, safe as a default
) -> Scene:
    """Compile the workcell. See the module docstring for the two variants.

    T_world_base: arm name → (4, 4) base pose (mounting face), metres.
    parts: the parts present, each at the pose it starts in.
    The cell's obstacles are ``geometry.obstacles``.
    """
    b = SceneBuilder(options.mesh_dir, options.density_kg_m3)
    body = _world_body(b, T_world_base, geometry, frozen, options)
    arms = sorted(T_world_base)
    names = [p.name for p in parts]
    for k, part in enumerate(parts):
        body.append(b.part(k, part))

    def body_name(side: tuple[str, str]) -> str:
        kind, name = side
        return f"{name}_link6" if kind == "tool" else f"part{names.index(name)}"

    welds = () if frozen is None else frozen.welds
    eq = [
        f'<weld body1="{body_name(w.a)}" body2="{body_name(w.b)}" solref="0.004 1"/>' for w in welds
    ]
    excl = [f'<exclude body1="{a}" body2="{c}"/>' for a, c in b.excludes]
    friction = options.friction
    xml = "\n".join(
        [
            '<mujoco model="furniplan workcell">',
            f'<option timestep="{options.timestep_s}" integrator="implicitfast" '
            'gravity="0 0 -9.81"/>',
            f'<default><geom friction="{friction} 0.005 0.0001" condim="3" '
            f'margin="{options.margin_m:.6g}"/></default>',
            '<visual><global offwidth="1280" offheight="720"/></visual>',
            "<asset>",
            '<texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" '
            'rgb2="0.8 0.85 0.9" width="32" height="32"/>',
            '<texture name="grid" type="2d" builtin="checker" rgb1="0.92 0.92 0.92" '
            'rgb2="0.78 0.78 0.8" width="256" height="256"/>',
            '<material name="grid" texture="grid" texrepeat="10 10"/>',
            *b.assets,
            "</asset>",
            '<worldbody><light pos="0 0 3" dir="0 0 -1" directional="true"/>',
            *body,
            "</worldbody>",
            "<contact>",
            *excl,
            "</contact>",
            "<equality>",
            *eq,
            "</equality>",
            "</mujoco>",
        ]
    )
    order = {a: tuple(geometry.tools_of(a)) for a in arms if geometry.tools_of(a)}
    return Scene(xml, b, arms, names, order)


def _world_body(
    b: SceneBuilder,
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    frozen: Frozen | None,
    options: SceneOptions,
) -> list[str]:
    """The fixed world's elements: the floor, the table, the obstacles, and each arm
    on its pedestal (frozen, or with hinges)."""
    table = options.table
    floor_z = 0.0 if table is None else -table[0]
    body = [
        f'<geom {b.name(Entity("floor"))} type="plane" size="2 2 0.05" material="grid" '
        f'pos="0 0 {floor_z:.6g}" friction="{options.friction} 0.005 0.0001"/>'
    ]
    if table is not None:
        height, (x0, y0, x1, y1) = table
        T = np.eye(4)
        T[:3, 3] = [0.5 * (x0 + x1), 0.5 * (y0 + y1), -0.5 * height]
        half = np.array([0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * height])
        body.append(box_xml(b, "table", obstacle_shape(T, half), "0.6 0.5 0.4 1"))
    for name, shape in geometry.obstacle_shapes():
        body.append(box_xml(b, name, shape, "0.55 0.35 0.3 1"))
    for k, mesh in enumerate(geometry.meshes):
        body.append(mesh_obstacle_xml(b, k, mesh, "0.55 0.35 0.3 1"))
    jaw_widths = {} if frozen is None or frozen.jaw_widths is None else frozen.jaw_widths
    for arm in sorted(T_world_base):
        q = None if frozen is None else frozen.arm_q[arm]
        body.append(pedestal_xml(arm, geometry, T_world_base[arm], b.namer(arm)))
        width = jaw_widths.get(arm, 0.0)
        xml, excludes = arm_xml(arm, geometry, T_world_base[arm], q, b.namer(arm), width)
        body.append(xml)
        b.excludes += excludes
    return body
