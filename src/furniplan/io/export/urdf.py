"""The plan's cell as URDF (``cell.urdf``), for MoveIt and other ROS users.

One ``robot`` rooted at ``world`` (the plan's world: metres, z up, z = 0 the work
surface's top): the surface (the floor as a thin plate under z = 0, or the table
from the floor up to its top), each arm's pedestal, the cell's obstacles as
boxes, or a mesh obstacle as its mesh (``meshes/obstacle_mesh_<k>.stl`` beside
``cell.urdf``, the link ``obstacle_mesh_<k>``, showing and colliding), and both arms.
Every link and joint of an arm carries its prefix (``a_``, ``b_`` as the ROS 2 export
names its joints), so the joints are
``a_shoulder_pan_joint`` ... ``b_wrist_3_joint``.

An arm is its model's standard DH chain (``robot/arm.py``), the same numbers the
planner uses: ``<prefix>base_link`` is the DH base frame (at zero joint angles the
arm stretches along its -x), joint k turns about z of DH frame k-1, and its origin
is the constant part of the link before it, Tz(d) Tx(a) Rx(alpha). So the joint
values are the plan's (and the controller's), and ``<prefix>flange`` is DH frame 6,
``<prefix>tcp`` the tool centre point. Links carry collision cylinders of the
arm's collision sizes between consecutive joints, not the maker's meshes.
Limits: the cell's joint limits and speeds (the data sheet's by default), and the maker's joint
torques (UR's "max. joint torques", as ``ur_description`` gives them).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from xml.etree import ElementTree as ET

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.poses import z_frame
from furniplan.io.export.sampler import UR_JOINTS
from furniplan.robot.arm import ArmModel
from furniplan.robot.cell_record import pedestal_height_m
from furniplan.robot.kinematics import dh_link_constants
from furniplan.robot.workcell import Workcell

_TORQUE_NM = {  # per joint, by family
    "ur3": (56.0, 56.0, 28.0, 12.0, 12.0, 12.0),
    "ur5": (150.0, 150.0, 150.0, 28.0, 28.0, 28.0),
    "ur10": (330.0, 330.0, 150.0, 56.0, 56.0, 56.0),
    "ur16": (330.0, 330.0, 150.0, 54.0, 54.0, 54.0),
}
_FAMILY = {"ur3": "ur3", "ur3e": "ur3", "ur5": "ur5", "ur5e": "ur5", "ur7e": "ur5",
           "ur10": "ur10", "ur10e": "ur10", "ur12e": "ur10", "ur16e": "ur16"}  # fmt: skip
FLOOR_PLATE_M = (4.0, 4.0, 0.01)  # the floor drawn as a plate this big under z = 0


def origin_attrs(T: NDArray[np.float64]) -> dict[str, str]:
    """``xyz`` and ``rpy`` (URDF's fixed-axis roll, pitch, yaw) of the pose ``T`` (4, 4)."""
    R = T[:3, :3]
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) > 1e-9:
        roll, yaw = math.atan2(R[2, 1], R[2, 2]), math.atan2(R[1, 0], R[0, 0])
    else:  # pitch at +-90 degrees: roll and yaw turn about one axis; all in yaw
        roll, yaw = 0.0, math.atan2(-R[0, 1], R[1, 1])
    return {"xyz": _floats(T[:3, 3]), "rpy": _floats((roll, pitch, yaw))}


def _floats(values: Iterable[float]) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)  # exact, and no "-0.0"


def cell_urdf(cell: Workcell, prefixes: Mapping[str, str], name: str) -> str:
    """The URDF text of ``cell``; ``prefixes``: arm → its links' and joints' prefix."""
    robot = ET.Element("robot", name=name)
    ET.SubElement(robot, "link", name="world")
    _surface(robot, cell)
    for k, obstacle in enumerate(cell.obstacles):
        size = 2.0 * obstacle.half_extents_m
        _fixed_box(robot, f"obstacle_{k}", obstacle.T_world_box, size)
    for k, mesh in enumerate(cell.meshes):
        _fixed_mesh(robot, f"obstacle_mesh_{k}", mesh.T_world_mesh, mesh_file(k))
    for arm in cell.arm_names:
        _pedestal(robot, cell, arm, prefixes[arm])
        _arm(robot, cell, arm, prefixes[arm])
    ET.indent(robot)
    head = (
        f'<?xml version="1.0"?>\n<!-- furniplan cell {cell.name!r}: metres, z up, z = 0 '
        "the work surface's top; joint values as the plan's -->\n"
    )
    return head + ET.tostring(robot, encoding="unicode") + "\n"


def _surface(robot: ET.Element, cell: Workcell) -> None:
    T = np.eye(4)
    if cell.surface.outline is None:
        size = np.array(FLOOR_PLATE_M)
        T[2, 3] = -0.5 * size[2]
        _fixed_box(robot, "floor", T, size)
        return
    x0, y0, x1, y1 = cell.surface.outline
    height = cell.surface.table_height_m
    T[:3, 3] = (0.5 * (x0 + x1), 0.5 * (y0 + y1), -0.5 * height)
    _fixed_box(robot, "table", T, np.array([x1 - x0, y1 - y0, height]))


def _fixed_box(robot: ET.Element, name: str, T: NDArray[np.float64], size: Iterable[float]) -> None:
    link = ET.SubElement(robot, "link", name=name)
    for tag in ("visual", "collision"):
        geometry = ET.SubElement(ET.SubElement(link, tag), "geometry")
        ET.SubElement(geometry, "box", size=_floats(size))
    _joint(robot, f"{name}_joint", "fixed", "world", name, T)


def mesh_file(k: int) -> str:
    """The file of mesh obstacle ``k``, beside ``cell.urdf``."""
    return f"meshes/obstacle_mesh_{k}.stl"


def urdf_meshes(cell: Workcell) -> dict[str, bytes]:
    """``mesh_file(k)`` → the binary STL of the cell's mesh obstacle k, in its own frame."""
    out = {}
    for k, m in enumerate(cell.meshes):
        stl = trimesh.Trimesh(m.vertices_m, m.faces, process=False).export(file_type="stl")
        assert isinstance(stl, bytes)  # binary STL
        out[mesh_file(k)] = stl
    return out


def _fixed_mesh(robot: ET.Element, name: str, T: NDArray[np.float64], path: str) -> None:
    """A fixed link of a mesh file (relative to ``cell.urdf``): it shows and collides."""
    link = ET.SubElement(robot, "link", name=name)
    for tag in ("visual", "collision"):
        geometry = ET.SubElement(ET.SubElement(link, tag), "geometry")
        ET.SubElement(geometry, "mesh", filename=path)
    _joint(robot, f"{name}_joint", "fixed", "world", name, T)


def _pedestal(robot: ET.Element, cell: Workcell, arm: str, prefix: str) -> None:
    """A cylinder from what the base stands on (the floor or the table's top) up to it."""
    base = cell.mount(arm).T_world_base[:3, 3]
    height = pedestal_height_m(cell, arm)
    if height <= 1e-9:
        return  # bolted to the surface
    T = np.eye(4)
    T[:3, 3] = (base[0], base[1], base[2] - 0.5 * height)
    name = f"{prefix}pedestal"
    link = ET.SubElement(robot, "link", name=name)
    for tag in ("visual", "collision"):
        geometry = ET.SubElement(ET.SubElement(link, tag), "geometry")
        ET.SubElement(geometry, "cylinder", radius=f"{cell.pedestal_of(arm):.9g}",
                      length=f"{height:.9g}")  # fmt: skip
    _joint(robot, f"{name}_joint", "fixed", "world", name, T)


def _arm(robot: ET.Element, cell: Workcell, arm: str, prefix: str) -> None:
    model = cell.model_of(arm)
    torque = _TORQUE_NM[_FAMILY[model.name]]
    links = [f"{prefix}base_link"] + [f"{prefix}link_{k + 1}" for k in range(6)]
    ET.SubElement(robot, "link", name=links[0])
    _joint(robot, f"{prefix}base_joint", "fixed", "world", links[0], cell.mount(arm).T_world_base)
    origin = np.eye(4)
    for k, joint in enumerate(UR_JOINTS):
        _link_with_tube(robot, links[k + 1], model, k)
        j = _joint(robot, prefix + joint, "revolute", links[k], links[k + 1], origin)
        ET.SubElement(j, "axis", xyz="0 0 1")
        limits = {
            "lower": f"{model.lower_rad[k]:.9g}",
            "upper": f"{model.upper_rad[k]:.9g}",
            "velocity": f"{model.max_speed_rad_s[k]:.9g}",
            "effort": f"{torque[k]:g}",
        }
        ET.SubElement(j, "limit", limits)
        origin = dh_link_constants(model)[k]
    ET.SubElement(robot, "link", name=f"{prefix}flange")
    _joint(robot, f"{prefix}flange_joint", "fixed", links[6], f"{prefix}flange", origin)
    ET.SubElement(robot, "link", name=f"{prefix}tcp")
    tcp = cell.tool_of(arm).T_flange_tcp
    _joint(robot, f"{prefix}tcp_joint", "fixed", f"{prefix}flange", f"{prefix}tcp", tcp)


def _link_with_tube(robot: ET.Element, name: str, model: ArmModel, k: int) -> None:
    """Link k + 1 with a collision cylinder from its joint to the next one's origin."""
    link = ET.SubElement(robot, "link", name=name)
    end = dh_link_constants(model)[k, :3, 3]
    length = float(np.linalg.norm(end))
    if length < 1e-9:
        return
    T = np.eye(4)
    T[:3, :3] = z_frame(end / length)
    T[:3, 3] = 0.5 * end
    z = model.sizes
    radius = (z.shoulder_radius, z.upper_arm_radius, z.forearm_radius, *[z.wrist_radius] * 3)[k]
    collision = ET.SubElement(link, "collision")
    ET.SubElement(collision, "origin", origin_attrs(T))
    geometry = ET.SubElement(collision, "geometry")
    ET.SubElement(geometry, "cylinder", radius=f"{radius:.9g}", length=f"{length:.9g}")


def _joint(
    robot: ET.Element, name: str, kind: str, parent: str, child: str, T: NDArray[np.float64]
) -> ET.Element:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "origin", origin_attrs(T))
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    return joint
