"""UR arm kinematics for the simulator: each arm's DH table, and the tool it carries.

The numbers are the one DH table of furniplan (``robot.arm``, UR's published DH
parameters), but the chain is composed here, link by link (``joint_offset``), not by
the planner's kinematics, so the MuJoCo replay checks the planner's forward and
inverse kinematics rather than repeating them. The shapes the arms collide by are the
planner's own (``arm_body.py``): an arm has no mesh, only its collision model, and one
model of each arm and tool serves both.
Joint convention: UR controller / ur_analytic_ik, q = 0 is the arm stretched
horizontally along the base's -x axis; the base frame sits on the mounting face.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.cell import plan_cell
from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.errors import ConfigError
from furniplan.plan import Plan
from furniplan.robot.arm import ARM_NAMES, arm_model
from furniplan.robot.link_shapes import LinkShape, obstacle_shape
from furniplan.robot.workcell import MeshObstacle

CUP_RADIUS_M = CUP_DIAMETER_M / 2  # the default vacuum tool's cup

JOINT_LIMIT_RAD = (2 * np.pi,) * 2 + (np.pi,) + (2 * np.pi,) * 3  # the maker's; elbow ±π
JOINT_SPEED_RAD_S = np.pi


@dataclass(frozen=True)
class ArmLimits:
    """One arm's joint limits: lower, upper (6,) radians; speed (6,) rad/s."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    speed: tuple[float, ...]


@dataclass(frozen=True)
class URGeometry:
    """The arms' kinematics, and the tools on them.

    name: the model ("ur5", ...) of arms not in ``arm_models``; d, a, alpha: (6,) its
        standard DH parameters, metres / radians. tool_length_m, cup_radius_m: the
        vacuum tool of arms not in ``arm_tools``; arm_tools: arm → its tool as plan.json
        records it. arm_models: arm → its model, for arms of another model than
        ``name``; arm_limits: arm → its joint limits, for arms whose limits are not
        their model's. obstacles: the cell's fixed boxes, each (name, its pose's 16
        numbers row by row, its 3 half sizes). tool_sets: arm → every tool it carries,
        spec → record, for arms that change tools in the plan (the first the one of
        ``arm_tools``): the scene mounts them all and switches off those not on.
        meshes: the cell's fixed meshes, each as itself (its convex pieces in MuJoCo).
    """

    name: str
    d: tuple[float, ...]
    a: tuple[float, ...]
    alpha: tuple[float, ...]
    tool_length_m: float = TOOL_LENGTH_M
    cup_radius_m: float = CUP_RADIUS_M
    arm_tools: dict[str, dict[str, object]] = field(default_factory=dict)
    arm_models: dict[str, str] = field(default_factory=dict)
    arm_limits: dict[str, ArmLimits] = field(default_factory=dict)
    obstacles: tuple[tuple[str, tuple[float, ...], tuple[float, ...]], ...] = ()
    tool_sets: dict[str, dict[str, dict[str, object]]] = field(default_factory=dict)
    meshes: tuple[MeshObstacle, ...] = ()

    def tools_of(self, arm: str) -> dict[str, dict[str, object]]:
        """Every tool ``arm`` carries in the plan, spec → record (a plan with tool
        changes); empty: its one tool of ``arm_tools``."""
        return self.tool_sets.get(arm, {}) if len(self.tool_sets.get(arm, {})) > 1 else {}

    def with_tools(self, tools: dict[str, dict[str, object]]) -> URGeometry:
        """This geometry with each arm carrying only its tool of ``tools`` (arm → record)."""
        return replace(self, arm_tools={**self.arm_tools, **tools}, tool_sets={})

    def obstacle_shapes(self) -> list[tuple[str, LinkShape]]:
        """The cell's obstacles as the planner's shapes (in the world), with their names."""
        return [
            (name, obstacle_shape(np.array(T, dtype=float).reshape(4, 4), np.array(half)))
            for name, T, half in self.obstacles
        ]

    def model_of(self, arm: str | None) -> str:
        """The model of ``arm`` (None: ``name``)."""
        return self.name if arm is None else self.arm_models.get(arm, self.name)

    def dh(self, arm: str | None = None) -> tuple[tuple[float, ...], ...]:
        """(d, a, alpha) of ``arm``'s model."""
        model = self.model_of(arm)
        if model == self.name:
            return self.d, self.a, self.alpha
        return _dh(model)

    def joint_offset(self, i: int, arm: str | None = None) -> NDArray[np.float64]:
        """(4, 4) fixed transform Tz(d_i) Tx(a_i) Rx(alpha_i) after joint i (0-based) of
        ``arm``'s model (None: ``name``)."""
        d, a, alpha = self.dh(arm)
        ca, sa = np.cos(alpha[i]), np.sin(alpha[i])
        return np.array(
            [
                [1.0, 0.0, 0.0, a[i]],
                [0.0, ca, -sa, 0.0],
                [0.0, sa, ca, d[i]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )

    def limits(self, arm: str) -> ArmLimits:
        """``arm``'s joint limits: the cell's, else its model's (the maker's)."""
        known = self.arm_limits.get(arm)
        if known is not None:
            return known
        model = arm_model(self.model_of(arm))
        return ArmLimits(
            tuple(-v for v in JOINT_LIMIT_RAD), JOINT_LIMIT_RAD,
            tuple(model.max_speed_rad_s.tolist()),
        )  # fmt: skip


def _dh(model: str) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    return arm_model(model).dh_table


UR_MODELS: dict[str, URGeometry] = {name: URGeometry(name, *_dh(name)) for name in ARM_NAMES}
"""The models the simulator knows, with the default tool: every model of ``robot.arm``."""


def ur_geometry(
    arm_model_name: str,
    tool_length_m: float = TOOL_LENGTH_M,
    cup_diameter_m: float = 2 * CUP_RADIUS_M,
    tools: dict[str, dict[str, object]] | None = None,
    arm_models: dict[str, str] | None = None,
    arm_limits: dict[str, ArmLimits] | None = None,
) -> URGeometry:
    """The geometry of ``arm_model_name`` (and of each arm of ``arm_models``) with those
    tools; the error lists the models known."""
    for model in (arm_model_name, *(arm_models or {}).values()):
        if model.lower() not in UR_MODELS:
            raise ConfigError(
                f"no simulator model for arm {model!r}; known: {', '.join(UR_MODELS)}"
            )
    name = arm_model_name.lower()
    return replace(
        UR_MODELS[name],
        tool_length_m=tool_length_m,
        cup_radius_m=0.5 * cup_diameter_m,
        arm_tools=dict(tools or {}),
        arm_models={k: v.lower() for k, v in (arm_models or {}).items() if v.lower() != name},
        arm_limits=dict(arm_limits or {}),
    )


def plan_geometry(plan: Plan, with_tools: bool = True) -> URGeometry:
    """The geometry of ``plan``'s arms: each its model, its joint limits and its tool
    (``with_tools``; else the plan's suction cup on every arm); the cell's obstacles
    and the staging racks of its steps."""
    geometry = ur_geometry(
        plan.arm_model,
        plan.tool_length_m,
        plan.cup_diameter_m,
        plan.tools if with_tools else None,
        arm_models={a: plan.model_of(a) for a in plan.T_world_base},
    )
    if with_tools and plan.arm_tools:  # tool changes: every tool each arm carries
        geometry = replace(geometry, tool_sets={a: plan.tool_records(a) for a in plan.arm_tools})
    racks = tuple(
        (w.name, tuple(w.T_world_box.ravel().tolist()), tuple(w.half_extents_m.tolist()))
        for st in plan.steps
        for w in st.rack
    )
    cell = plan_cell(plan)
    if cell is None:
        return replace(geometry, obstacles=racks) if racks else geometry
    limits = {}
    for a in cell.arm_names:
        m = cell.model_of(a)
        if not (m.has_maker_limits and m.has_maker_speeds):
            limits[a] = ArmLimits(
                tuple(m.lower_rad.tolist()), tuple(m.upper_rad.tolist()),
                tuple(m.max_speed_rad_s.tolist()),
            )  # fmt: skip
    boxes = tuple(
        (o.name, tuple(o.T_world_box.ravel().tolist()), tuple(o.half_extents_m.tolist()))
        for o in cell.obstacles
    )
    # The staging racks stand in the cell as its fixed boxes do.
    return replace(geometry, arm_limits=limits, obstacles=boxes + racks, meshes=cell.meshes)


def plan_table(plan: Plan) -> tuple[float, tuple[float, float, float, float]] | None:
    """(height, outline) of the table ``plan``'s cell stands the assembly on, or None."""
    cell = plan_cell(plan)
    if cell is None or cell.surface.outline is None:
        return None
    return cell.surface.table_height_m, cell.surface.outline
