"""``Workcell``: the two arms, their pedestals, tools and the floor.

By default (the paper's cell) arm "A" stands at (0.5, 0, 0.25) m and arm "B"
at (-0.5, 0, 0.25) m, each on a 0.25 m pedestal, both facing the assembly at
the origin on the floor z = 0. "Facing" means the direction the arm stretches
at zero joint angles (DH -x) points horizontally at the assembly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.errors import ConfigError
from furniplan.robot.arm import ArmModel, arm_model
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool
from furniplan.robot.tool_specs import tool_mass_kg

if TYPE_CHECKING:  # loaded where used: reading a cell file needs no kinematics kernels
    from furniplan.robot.arm_collision import ArmCollisionModel
    from furniplan.robot.kinematics import ArmKinematics

DEFAULT_BASES: Mapping[str, tuple[float, float, float]] = {
    "A": (0.5, 0.0, 0.25),
    "B": (-0.5, 0.0, 0.25),
}

# Joint angles of the resting pose: upper arm up, forearm rising 45 degrees
# towards the assembly, tool pointing down; high above the assembly's side, clear
# of the pedestal, the floor and the other arm, and away from singularities.
HOME_Q = np.array([0.0, -np.pi / 2, np.pi / 4, -np.pi / 4, -np.pi / 2, 0.0])
HOME_Q.setflags(write=False)

_PEDESTAL_RIM_M = 0.025  # how far the pedestal reaches beyond the base housing


@dataclass(frozen=True)
class Surface:
    """What parts rest on, at the cell's z = 0: the floor (``table_height_m`` 0), or a
    table ``table_height_m`` above the floor with its outline (x_min, y_min, x_max,
    y_max), metres."""

    table_height_m: float = 0.0
    outline: tuple[float, float, float, float] | None = None

    @property
    def is_table(self) -> bool:
        return self.outline is not None


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A fixed box of the cell. T_world_box: (4, 4) its centre and axes; half_extents_m:
    (3,) half its size along them."""

    name: str
    T_world_box: NDArray[np.float64]
    half_extents_m: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MeshObstacle:
    """A fixed mesh of the cell (a column, a fence, a fixture as modelled).

    T_world_mesh: (4, 4) the mesh's own frame in the world.
    vertices_m: (n, 3) float and faces: (m, 3) int, the mesh in its own frame, metres.
    cover: boxes in the world that together contain the mesh (``geometry.mesh_cover``):
        what the planner keeps clear of; the checker and MuJoCo use the mesh itself.
    """

    name: str
    T_world_mesh: NDArray[np.float64]
    vertices_m: NDArray[np.float64]
    faces: NDArray[np.int64]
    cover: tuple[Obstacle, ...]


@dataclass(frozen=True, eq=False)
class ToolChanger:
    """An arm's tool changer: the stand its tools wait on.

    T_world_dock: (4, 4) float, the arm's flange pose when it docks at the stand (the
        flange pointing down, the tools hanging below it).
    tools: the specs of the tools on the stand (as ``--tool`` names them).
    change_s: the seconds one change takes at the dock (the old tool left, the new
        one locked on).
    lock_out: the controller's standard digital output that locks the changer's
        coupling (high: a tool locked on; low: released to the stand); the robot
        exports drive it (``LOCK_OUT_DEFAULT``, clear of the hand-over pins 0 and 1).
    """

    T_world_dock: NDArray[np.float64]
    tools: tuple[str, ...]
    change_s: float
    lock_out: int = 2


@dataclass(frozen=True, eq=False)
class ArmMount:
    """Where one arm stands. T_world_base: (4, 4) float, its DH base frame in the world."""

    name: str
    T_world_base: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Workcell:
    """The cell both arms work in.

    arm: the arm model of arms not named in ``models`` (in the paper's cell, both).
    tool: the tool of arms not named in ``tools`` (the vacuum gripper).
    mounts: one per arm, in order ("A", "B").
    floor_z: height of the floor, metres.
    tools: arm name → its tool, for arms whose tool is not ``tool``.
    pedestal_radius_m: radius of the cylindrical pedestal under each base
        (from the floor up to the base). ``default_workcell`` makes it 25 mm
        wider than the base housing, like a mounting plate: 0.1 m for the UR5.
    models: arm name → its model, for arms whose model is not ``arm``.
    pedestals: arm name → its pedestal's radius, for arms whose pedestal is not
        ``pedestal_radius_m``.
    obstacles: fixed boxes of the cell, which every arm, its tool and what it
        carries stay clear of.
    meshes: fixed meshes of the cell; the planner keeps clear of their covers
        (``fixed_boxes``).
    payloads: arm name → its payload (kg, tool and part together), for arms whose
        payload is not their model's.
    offers: arm name → the tools it may use (``--tool auto`` picks from them, as
        ``--tool`` names them), for arms with another offer than the default one.
    tool_masses: tool spec → its mass (kg), for tools whose mass is not
        ``TOOL_MASS_KG``'s.
    surface: where the assembly and the staged parts rest, at z = ``floor_z``: the
        floor, or a table (its height above the floor, and outline).
    staging: rectangles (x_min, y_min, x_max, y_max) of the surface where parts may
        wait; empty: anywhere on it.
    name: the cell's name ("paper" for the default).
    changers: arm name → its tool changer, for arms that have one.
    """

    arm: ArmModel
    tool: VacuumTool = field(default_factory=VacuumTool)
    mounts: tuple[ArmMount, ...] = ()
    floor_z: float = 0.0
    pedestal_radius_m: float = 0.1
    tools: tuple[tuple[str, Tool], ...] = ()
    models: tuple[tuple[str, ArmModel], ...] = ()
    pedestals: tuple[tuple[str, float], ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    payloads: tuple[tuple[str, float], ...] = ()
    offers: tuple[tuple[str, tuple[str, ...]], ...] = ()
    tool_masses: tuple[tuple[str, float], ...] = ()
    surface: Surface = field(default_factory=lambda: Surface())
    staging: tuple[tuple[float, float, float, float], ...] = ()
    name: str = "paper"
    changers: tuple[tuple[str, ToolChanger], ...] = ()
    meshes: tuple[MeshObstacle, ...] = ()

    @property
    def fixed_boxes(self) -> tuple[Obstacle, ...]:
        """What the planner keeps clear of: the boxes, and the boxes covering the meshes."""
        return self.obstacles + tuple(b for m in self.meshes for b in m.cover)

    def changer_of(self, name: str) -> ToolChanger | None:
        """Arm ``name``'s tool changer, or None."""
        return dict(self.changers).get(name)

    def own_offer_of(self, name: str) -> tuple[str, ...] | None:
        """The tools the cell gives arm ``name`` itself (its ``tools``), or None."""
        return dict(self.offers).get(name)

    def payload_of(self, name: str) -> float:
        """What arm ``name`` may carry, kg: its tool and the part together."""
        return dict(self.payloads).get(name, self.model_of(name).payload_kg)

    def offer_of(self, name: str) -> tuple[str, ...] | None:
        """The tools arm ``name`` may use (specs): its own, then those on its tool
        changer's stand; None: the default offer."""
        own = self.own_offer_of(name)
        changer = self.changer_of(name)
        if changer is None:
            return own
        return tuple(dict.fromkeys((*(own or ()), *changer.tools)))

    def tool_mass(self, tool: Tool) -> float:
        """The mass of ``tool``, kg."""
        return dict(self.tool_masses).get(tool.spec, tool_mass_kg(tool))

    def model_of(self, name: str) -> ArmModel:
        """The model of arm ``name``."""
        return dict(self.models).get(name, self.arm)

    def pedestal_of(self, name: str) -> float:
        """The radius of the pedestal under arm ``name``."""
        return dict(self.pedestals).get(name, self.pedestal_radius_m)

    def with_tools(self, tools: Mapping[str, Tool]) -> Workcell:
        """This cell with ``tools`` (arm → tool) on the arms they name."""
        merged = dict(self.tools) | dict(tools)
        return replace(self, tools=tuple((a, merged[a]) for a in self.arm_names if a in merged))

    def tool_of(self, name: str) -> Tool:
        """The tool on arm ``name``."""
        return dict(self.tools).get(name, self.tool)

    def tool_for_grip(self, name: str, grip_m: float) -> Tool:
        """Arm ``name``'s tool as it holds a part ``grip_m`` wide (jaws: the fingers
        over their travel from open to closed on it; a cup: itself)."""
        tool = self.tool_of(name)
        if isinstance(tool, ParallelJawTool) and grip_m > 0.0:
            return tool.for_grip(grip_m)
        return tool

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.mounts)

    def mount(self, name: str) -> ArmMount:
        for m in self.mounts:
            if m.name == name:
                return m
        raise ConfigError(f"no arm {name!r} in the workcell; arms: {', '.join(self.arm_names)}")

    def kinematics(self, name: str) -> ArmKinematics:
        """Kinematics of arm ``name`` with the TCP of its tool."""
        from furniplan.robot.kinematics import ArmKinematics

        return ArmKinematics(
            self.model_of(name), self.mount(name).T_world_base, self.tool_of(name).T_flange_tcp
        )

    def collision_model(
        self, name: str, margin_m: float = 0.0, tool: Tool | None = None
    ) -> ArmCollisionModel:
        """A fresh collision model of arm ``name`` (with its pedestal), with its tool
        or ``tool`` (the same tool at another opening)."""
        from furniplan.robot.arm_collision import ArmCollisionModel
        from furniplan.robot.posed_arm import Surroundings

        obstacles = tuple((o.T_world_box, o.half_extents_m) for o in self.fixed_boxes)
        return ArmCollisionModel(
            self.kinematics(name),
            self.tool_of(name) if tool is None else tool,
            around=Surroundings(self.pedestal_of(name), self.floor_z, obstacles),
            margin_m=margin_m,
            name=name,
        )

    def home(self, name: str) -> NDArray[np.float64]:
        """(6,) float, the resting configuration of arm ``name``."""
        self.mount(name)
        return HOME_Q.copy()

    def shoulder_centre(self, name: str) -> NDArray[np.float64]:
        """(3,) float, world position of arm ``name``'s shoulder centre (0, 0, d1)."""
        d1 = self.model_of(name).d1
        return (self.mount(name).T_world_base @ np.array([0.0, 0.0, d1, 1.0]))[:3]

    def tcp_reach_of(self, name: str) -> float:
        """Largest distance from arm ``name``'s shoulder centre to its TCP."""
        return self.model_of(name).reach_m(self.tool_of(name).length_m)

    @property
    def tcp_reach_m(self) -> float:
        """Largest distance from a shoulder centre to the TCP (the arm reaching farthest
        with its tool)."""
        return max(self.tcp_reach_of(a) for a in self.arm_names)

    @property
    def arm_models(self) -> dict[str, str]:
        """Arm name → its model's name."""
        return {a: self.model_of(a).name for a in self.arm_names}


def base_facing(position: ArrayLike, target: ArrayLike) -> NDArray[np.float64]:
    """(4, 4) base pose at ``position`` turned about z so the arm's zero-angle
    direction (DH -x) points horizontally at ``target``."""
    p = np.asarray(position, dtype=float)
    t = np.asarray(target, dtype=float)
    d = t[:2] - p[:2]
    if np.linalg.norm(d) < 1e-9:
        raise ConfigError(f"arm base at {p.tolist()} stands on the target; cannot face it")
    yaw = np.arctan2(d[1], d[0]) + np.pi  # -x_base along d
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = p
    return T


def yawed(position: Sequence[float], yaw_deg: float) -> NDArray[np.float64]:
    """(4, 4) pose at ``position`` (3,) turned ``yaw_deg`` about z."""
    yaw = math.radians(yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = position
    return T


def pedestal_radius_m(model: ArmModel) -> float:
    """The pedestal of the default cell under an arm ``model``: a mounting plate a rim
    wider than its base housing."""
    return model.sizes.base_radius + _PEDESTAL_RIM_M


def default_workcell(
    arm: str = "ur5",
    bases: Mapping[str, Sequence[float]] | None = None,
    target: Sequence[float] = (0.0, 0.0, 0.0),
    tool: VacuumTool | None = None,
    floor_z: float = 0.0,
    tools: Mapping[str, Tool] | None = None,
) -> Workcell:
    """The paper's cell: two ``arm`` arms at ``bases`` (default ``DEFAULT_BASES``,
    metres) facing ``target``, each on a pedestal down to the floor; ``tools``:
    arm → tool, for arms that carry another tool than ``tool``."""
    model = arm_model(arm)
    positions = DEFAULT_BASES if bases is None else bases
    mounts = []
    for name, pos in positions.items():
        pos = tuple(float(v) for v in pos)
        if len(pos) != 3:
            raise ConfigError(f"arm {name!r}: base position needs x, y, z; got {pos}")
        if pos[2] < floor_z:
            raise ConfigError(f"arm {name!r}: base at z = {pos[2]} m is below the floor")
        mounts.append(ArmMount(name, base_facing(pos, target)))
    return Workcell(
        arm=model,
        tool=VacuumTool() if tool is None else tool,
        mounts=tuple(mounts),
        floor_z=floor_z,
        pedestal_radius_m=pedestal_radius_m(model),
        tools=tuple((tools or {}).items()),
    )


def reach_check(
    workcell: Workcell,
    point: ArrayLike,
    R_world_tcp: ArrayLike | None = None,
) -> tuple[tuple[str, ...], dict[str, float]]:
    """Which arms can bring the TCP to ``point`` (3,), metres.

    Returns the names of the arms that reach it and, per arm, the distance
    from its shoulder centre to the point. Without ``R_world_tcp`` an arm
    reaches the point when that distance is within its TCP reach (necessary;
    some orientations may still fail). With ``R_world_tcp`` (3, 3), it reaches
    when IK finds a solution within the joint limits for that orientation.
    """
    p = np.asarray(point, dtype=float)
    names: list[str] = []
    distances: dict[str, float] = {}
    for name in workcell.arm_names:
        dist = float(np.linalg.norm(p - workcell.shoulder_centre(name)))
        distances[name] = dist
        if R_world_tcp is None:
            ok = dist <= workcell.tcp_reach_of(name)
        else:
            T = np.eye(4)
            T[:3, :3] = np.asarray(R_world_tcp, dtype=float)
            T[:3, 3] = p
            ok = bool(workcell.kinematics(name).ik(T))
        if ok:
            names.append(name)
    return tuple(names), distances
