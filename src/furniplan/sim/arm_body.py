"""One arm of the MuJoCo workcell, built from the planner's own collision shapes.

The arms have no meshes, only collision models: the replay collides exactly the
shapes the planner certifies its motions with (``robot.link_shapes.arm_shapes``:
base, links, flange and tool, and the pedestal), posed by the simulator's own
kinematics (``arms.py``: the chain of each arm's DH table), so a contact the replay finds is one of
the planner's shapes, never of a second drawing of the tool. A parallel
gripper's finger shapes ride on slide joints (kinematic variant) or stand at
the opening asked (static variant).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from furniplan.robot.arm import arm_model
from furniplan.robot.link_shapes import LinkShape, arm_shapes, pedestal_shape
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool
from furniplan.robot.tool_specs import tool_from_dict
from furniplan.robot.workcell import pedestal_radius_m
from furniplan.sim.arms import URGeometry
from furniplan.sim.pose_attrs import fmt, pose_attrs, rz

TOOL_LINK = 7  # the tool counts as link 7 of its arm; the base as link 0
_SIDES = (("l", -1.0), ("r", 1.0))

# (entity kind, arm, link) and the shape (and, of one of several tools, its spec), to a
# geom's name attribute.
Namer = Callable[..., str]


def arm_tool(geometry: URGeometry, arm: str) -> Tool:
    """The tool on ``arm`` as the plan records it (jaws closed: the slides open them)."""
    rec = geometry.arm_tools.get(arm)
    if not rec:
        return VacuumTool(
            length_m=geometry.tool_length_m, cup_diameter_m=2.0 * geometry.cup_radius_m
        )
    tool = tool_from_dict(rec)
    return tool.with_opening(0.0) if isinstance(tool, ParallelJawTool) else tool


def arm_shapes_of(geometry: URGeometry, arm: str) -> tuple[LinkShape, ...]:
    """The planner's shapes of ``arm`` with its tool, in DH link frames."""
    return arm_shapes(arm_model(geometry.model_of(arm)), arm_tool(geometry, arm))


def _record_tool(rec: dict[str, object]) -> Tool:
    tool = tool_from_dict(rec)
    return tool.with_opening(0.0) if isinstance(tool, ParallelJawTool) else tool


def tool_shapes_of(
    geometry: URGeometry, arm: str
) -> list[tuple[str | None, tuple[LinkShape, ...], Tool]]:
    """Per tool ``arm`` carries: its spec (None for an arm with one tool), the planner's
    shapes of the arm with it, and the tool; the first the tool it starts with."""
    tools = geometry.tools_of(arm)
    if not tools:
        return [(None, arm_shapes_of(geometry, arm), arm_tool(geometry, arm))]
    model = arm_model(geometry.model_of(arm))
    out: list[tuple[str | None, tuple[LinkShape, ...], Tool]] = []
    for spec, rec in tools.items():
        tool = _record_tool(rec)
        out.append((spec, arm_shapes(model, tool), tool))
    return out


def tcp_site_name(arm: str, k: int) -> str:
    """The TCP site of ``arm``'s k-th tool (``tool_shapes_of``'s order)."""
    return f"{arm}_tcp" if k == 0 else f"{arm}_tcp{k}"


OFF = ' contype="0" conaffinity="0"'
"""The attributes of a geom of a tool not on the arm when the scene starts (its
colour's alpha 0 too): ``Scene.set_tool`` switches tools on and off."""


def _geom(shape: LinkShape, T_body_shape: NDArray[np.float64], name: str, rgba: str) -> str:
    if shape.kind == "box":
        assert shape.half_extents is not None
        size = " ".join(f"{float(h):.6g}" for h in shape.half_extents)
    else:
        size = f"{shape.radius_m:.6g} {shape.half_length_m:.6g}"
    where = pose_attrs(T_body_shape)
    return f'<geom type="{shape.kind}" size="{size}" {where} {name} rgba="{rgba}"/>'


def _side(shape: LinkShape) -> str:
    """ "l" or "r" for a finger's shape (it moves with its slide), else ""."""
    tail = shape.name.rsplit("_", 1)[-1]
    return tail if shape.name.startswith("tool_") and tail in ("l", "r") else ""


def arm_xml(
    arm: str,
    geometry: URGeometry,
    T_world_base: NDArray[np.float64],
    q: NDArray[np.float64] | None,
    name: Namer,
    jaw_width: float = 0.0,
) -> tuple[str, list[tuple[str, str]]]:
    """The arm's bodies (``q`` None: hinges; else frozen at ``q``) and the body pairs
    MuJoCo must not collide (it filters a body's parent, but not a static one).

    name(link, shape): the geom's name attribute (link 0 base, 1..6, ``TOOL_LINK``).
    """
    tools = tool_shapes_of(geometry, arm)
    shapes = tools[0][1]
    # Every tool the arm carries hangs on its flange (``Scene.set_tool`` switches off all
    # but the one on): the arm's own shapes once, each tool's shapes with its spec.
    link_geoms: list[tuple[str | None, LinkShape]] = [(None, s) for s in shapes]
    if len(tools) > 1:
        link_geoms = [(None, s) for s in shapes if not s.name.startswith("tool_")]
        link_geoms += [
            (spec, s) for spec, mine, _ in tools for s in mine if s.name.startswith("tool_")
        ]
    limits = geometry.limits(arm)
    out = [f'<body name="{arm}_base" {pose_attrs(T_world_base)}>']
    out += [_geom(s, s.T_link_shape, name(0, s), "0.3 0.3 0.35 1") for s in shapes if s.link == 0]
    T_offset = np.eye(4)  # fixed transform from the previous body to this one
    for i in range(6):
        link = i + 1
        T = T_offset if q is None else T_offset @ rz(float(q[i]))
        out.append(f'<body name="{arm}_link{link}" {pose_attrs(T)}>')
        if q is None:
            lo, hi = limits.lower[i], limits.upper[i]
            out.append(
                f'<joint name="{arm}_j{i}" type="hinge" axis="0 0 1" '
                f'range="{lo:.6g} {hi:.6g}" limited="false"/>'
            )
        # The planner's link frame is this body's after the joint's fixed offset.
        T_body_link = geometry.joint_offset(i, arm)
        for spec, s in link_geoms:
            if s.link == link and not _side(s):
                of_tool = s.name.startswith("tool_")
                off = spec is not None and spec != tools[0][0]
                out.append(
                    _geom(
                        s,
                        T_body_link @ s.T_link_shape,
                        _tool_name(name, s, spec) + (OFF if off else "")
                        if of_tool
                        else name(link, s),
                        ("0.2 0.2 0.2 0" if off else "0.2 0.2 0.2 1")
                        if of_tool
                        else "0.7 0.7 0.75 1",
                    )  # fmt: skip
                )
        T_offset = geometry.joint_offset(i, arm)
    # Every parallel gripper's fingers ride on the same two slides (one is on at a time).
    fingers = [(mine, _spec_namer(name, spec, spec is not None and spec != tools[0][0]))
               for spec, mine, t in tools if isinstance(t, ParallelJawTool)]  # fmt: skip
    out += _fingers(arm, fingers, geometry.joint_offset(5, arm), q is None, jaw_width)
    z0 = geometry.dh(arm)[0][5]
    out.append(f'<site name="{arm}_flange" pos="0 0 {z0:.6g}" size="0.005"/>')
    for k, (_, _, tool) in enumerate(tools):
        site = tcp_site_name(arm, k)
        out.append(f'<site name="{site}" pos="0 0 {z0 + tool.length_m:.6g}" size="0.005"/>')
    out.append("</body>" * 6 + "</body>")
    excludes = [(f"{arm}_link1", f"{arm}_base")]
    if T_world_base[2, 3] > 0:
        excludes.append((f"{arm}_link1", f"{arm}_pedestal"))
    if any(isinstance(t, ParallelJawTool) for _, _, t in tools):
        # A finger hangs off link 6 as the planner's tool does: link 5 is next to it.
        excludes += [(f"{arm}_finger_{side}", f"{arm}_link5") for side, _ in _SIDES]
    return "\n".join(out), excludes


def _tool_name(name: Namer, shape: LinkShape, spec: str | None) -> str:
    """The name attribute of a geom of the tool ``spec`` (None: the arm's one tool)."""
    return name(TOOL_LINK, shape) if spec is None else name(TOOL_LINK, shape, spec)


def _spec_namer(name: Namer, spec: str | None, off: bool = False) -> Namer:
    return lambda link, shape: _tool_name(name, shape, spec) + (OFF if off else "")


def _fingers(
    arm: str,
    grippers: list[tuple[tuple[LinkShape, ...], Namer]],
    T_body_flange: NDArray[np.float64],
    kinematic: bool,
    width: float,
) -> list[str]:
    """Per side a finger body holding that side's shapes of every gripper the arm
    carries (``grippers``: each one's shapes, modelled closed, and how its geoms are
    named), on a slide along the grasp axis whose position is half the opening
    (kinematic variant; else fixed at ``width`` apart)."""
    out: list[str] = []
    for side, s in _SIDES:
        mine = [(sh, name) for shapes, name in grippers for sh in shapes if _side(sh) == side]
        if not mine:
            continue
        pos = "0 0 0" if kinematic else f"{s * width / 2:.6g} 0 0"
        out.append(f'<body name="{arm}_finger_{side}" pos="{pos}">')
        if kinematic:
            out.append(
                f'<joint name="{arm}_f{side}" type="slide" axis="{s:g} 0 0" limited="false"/>'
            )
        for sh, name in mine:
            attrs = name(TOOL_LINK, sh)
            rgba = "0.1 0.4 0.9" if "pad" in sh.name else "0.3 0.3 0.3"
            rgba += " 0" if OFF in attrs else " 1"  # a tool not on at the start: unseen
            out.append(_geom(sh, T_body_flange @ sh.T_link_shape, attrs, rgba))
        out.append("</body>")
    return out


def pedestal_xml(
    arm: str, geometry: URGeometry, T_world_base: NDArray[np.float64], name: Namer
) -> str:
    """The pedestal under the base, the planner's cylinder from the floor up (none for a
    base on the floor)."""
    if T_world_base[2, 3] <= 0:
        return ""
    radius = pedestal_radius_m(arm_model(geometry.model_of(arm)))
    shape = pedestal_shape(T_world_base, radius, 0.0)
    T = shape.T_link_shape  # in the world: the body stands at its centre
    turn = np.eye(4)
    turn[:3, :3] = T[:3, :3]
    return (
        f'<body name="{arm}_pedestal" pos="{fmt(T[:3, 3])}">'
        f"{_geom(shape, turn, name(-1, shape), '0.5 0.5 0.5 1')}</body>"
    )
