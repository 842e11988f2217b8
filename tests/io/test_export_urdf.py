"""``furniplan export --format urdf``: the plan's cell as URDF, parsed with
``xml.etree`` and its joint chains composed with numpy against the planner's forward
kinematics; the surface, pedestals and obstacles as boxes and cylinders; refusals."""

from __future__ import annotations

import lzma
import math
from dataclasses import replace
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
import yaml
from conftest import run_command

from furniplan.cell import cell_to_dict, load_cell, plan_cell
from furniplan.errors import ConfigError
from furniplan.io import (
    UR_JOINTS,
    PlanSource,
    export_files,
    export_plan,
    origin_attrs,
    read_plan,
    source_of,
)
from furniplan.robot import dh_frames

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"
UR10E = ROOT / "examples" / "cells" / "ur10e-table.yaml"


@pytest.fixture(scope="module")
def shipped_file(tmp_path_factory) -> Path:
    """The shipped plan of the box (planned in the paper's cell), unpacked."""
    path = tmp_path_factory.mktemp("shipped") / "plan.json"
    path.write_bytes(lzma.decompress(SHIPPED.read_bytes()))
    return path


@pytest.fixture(scope="module")
def paper_plan(shipped_file):
    return read_plan(shipped_file)


def in_cell(plan, cell_file: Path):
    """``plan`` as if planned in the cell of ``cell_file`` (its record and bases)."""
    cell = load_cell(cell_file)
    return replace(
        plan,
        cell=cell_to_dict(cell),
        arm_model=cell.model_of("A").name,
        arm_models=cell.arm_models,
        T_world_base={a: cell.mount(a).T_world_base for a in cell.arm_names},
    )


def urdf_of(plan) -> ET.Element:
    text = export_files(source_of(plan), "urdf")["cell.urdf"]
    assert text.startswith('<?xml version="1.0"?>')
    return ET.fromstring(text)


def pose_of(origin: ET.Element | None) -> np.ndarray:
    """(4, 4) of a URDF ``origin`` (xyz, rpy: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    T = np.eye(4)
    if origin is None:
        return T
    x, y, z = (float(v) for v in origin.get("xyz", "0 0 0").split())
    r, p, w = (float(v) for v in origin.get("rpy", "0 0 0").split())
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(w), -math.sin(w), 0], [math.sin(w), math.cos(w), 0], [0, 0, 1]])
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = (x, y, z)
    return T


def chain_pose(robot: ET.Element, link: str, q: dict[str, float]) -> np.ndarray:
    """World pose of ``link``: its joints' origins and turns about their axes composed
    from ``world`` down (``q``: revolute joint name → angle)."""
    by_child = {j.find("child").get("link"): j for j in robot.iter("joint")}
    path = []
    while link != "world":
        joint = by_child[link]
        path.append(joint)
        link = joint.find("parent").get("link")
    T = np.eye(4)
    for joint in reversed(path):
        T = T @ pose_of(joint.find("origin"))
        if joint.get("type") == "revolute":
            axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])
            assert np.allclose(axis, [0, 0, 1])
            a = q[joint.get("name")]
            R = np.eye(4)
            R[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
            T = T @ R
    return T


def test_the_urdf_is_one_tree_rooted_at_the_world(paper_plan):
    robot = urdf_of(paper_plan)
    links = [link.get("name") for link in robot.iter("link")]
    joints = list(robot.iter("joint"))
    assert len(set(links)) == len(links) and "world" in links
    assert len({j.get("name") for j in joints}) == len(joints)
    children = [j.find("child").get("link") for j in joints]
    assert sorted(children) == sorted(n for n in links if n != "world")
    assert {j.find("parent").get("link") for j in joints} <= set(links)
    names = {j.get("name") for j in joints if j.get("type") == "revolute"}
    assert names == {p + j for p in ("a_", "b_") for j in UR_JOINTS}


@pytest.mark.parametrize("cell_file", [None, UR10E], ids=["paper", "ur10e-table"])
def test_the_joint_chain_reproduces_the_forward_kinematics(paper_plan, cell_file):
    plan = paper_plan if cell_file is None else in_cell(paper_plan, cell_file)
    robot = urdf_of(plan)
    cell = plan_cell(plan)
    rng = np.random.default_rng(7)
    for arm, prefix in (("A", "a_"), ("B", "b_")):
        kin = cell.kinematics(arm)
        model = cell.model_of(arm)
        for q in [np.zeros(6), *rng.uniform(-math.pi, math.pi, (4, 6))]:
            angles = {prefix + j: float(v) for j, v in zip(UR_JOINTS, q, strict=True)}
            flange = kin.T_world_base @ dh_frames(model, q)[6]
            np.testing.assert_allclose(chain_pose(robot, f"{prefix}flange", angles), flange,
                                       atol=1e-8)  # fmt: skip
            np.testing.assert_allclose(chain_pose(robot, f"{prefix}tcp", angles), kin.tcp(q),
                                       atol=1e-8)  # fmt: skip


def test_joint_limits_are_the_cells(paper_plan, tmp_path):
    data = yaml.safe_load(UR10E.read_text())
    data["arms"]["A"]["joint_limits_deg"] = [[-170, 170], [-180, 0], [-150, 150],
                                             [-360, 360], [-360, 360], [-360, 360]]  # fmt: skip
    narrow = tmp_path / "narrow.yaml"
    narrow.write_text(yaml.safe_dump(data))
    robot = urdf_of(in_cell(paper_plan, narrow))
    limits = {
        j.get("name"): j.find("limit") for j in robot.iter("joint") if j.find("limit") is not None
    }
    a_pan, b_elbow = limits["a_shoulder_pan_joint"], limits["b_elbow_joint"]
    assert float(a_pan.get("lower")) == pytest.approx(math.radians(-170))
    assert float(limits["a_shoulder_lift_joint"].get("upper")) == pytest.approx(0.0)
    assert float(b_elbow.get("upper")) == pytest.approx(math.pi)
    assert float(a_pan.get("velocity")) == pytest.approx(math.radians(120))
    assert (
        float(a_pan.get("effort")) == 330.0
        and float(limits["a_wrist_1_joint"].get("effort")) == 56.0
    )


def test_the_table_obstacle_and_pedestals_are_where_the_cell_has_them(paper_plan):
    robot = urdf_of(in_cell(paper_plan, UR10E))
    links = {link.get("name"): link for link in robot.iter("link")}
    joints = {j.find("child").get("link"): j for j in robot.iter("joint")}
    size = [float(v) for v in links["table"].find("collision/geometry/box").get("size").split()]
    assert size == pytest.approx([2.6, 1.8, 0.75])
    assert pose_of(joints["table"].find("origin"))[:3, 3] == pytest.approx([0, 0, -0.375])
    box = links["obstacle_0"].find("collision/geometry/box")
    assert [float(v) for v in box.get("size").split()] == pytest.approx([0.2, 0.2, 0.2])
    assert pose_of(joints["obstacle_0"].find("origin"))[:3, 3] == pytest.approx([1.15, 0.75, 0.1])
    assert "a_pedestal" not in links  # bolted to the table top
    paper = urdf_of(paper_plan)
    links = {link.get("name"): link for link in paper.iter("link")}
    joints = {j.find("child").get("link"): j for j in paper.iter("joint")}
    cylinder = links["a_pedestal"].find("collision/geometry/cylinder")
    assert float(cylinder.get("length")) == pytest.approx(0.25)
    assert pose_of(joints["a_pedestal"].find("origin"))[:3, 3] == pytest.approx([0.5, 0, 0.125])
    assert "floor" in links and "table" not in links


def test_origin_attrs_round_trip_a_pitch_of_ninety_degrees():
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # Ry(90°)
    T[:3, 3] = (0.1, 0.2, 0.3)
    back = pose_of(ET.Element("origin", origin_attrs(T)))
    np.testing.assert_allclose(back, T, atol=1e-12)


def test_the_cli_writes_cell_urdf_and_refuses_a_plan_without_arms(
    shipped_file, paper_plan, tmp_path, capsys
):
    written = export_plan(shipped_file, "urdf", tmp_path / "urdf")
    assert [p.name for p in written] == ["cell.urdf"]
    ET.parse(written[0])
    out = tmp_path / "seq"
    assert run_command(["plan", str(ROOT / "examples" / "box"), "--units", "mm", "--no-arms",
                        "--out", str(out), "--quiet"]) == 0  # fmt: skip
    capsys.readouterr()
    code = run_command(["export", str(out / "plan.json"), "--format", "urdf",
                        "--out", str(tmp_path / "none")])  # fmt: skip
    err = " ".join(capsys.readouterr().err.split())
    assert code == 1 and "the plan has no arm steps" in err and "Traceback" not in err
    assert not (tmp_path / "none" / "cell.urdf").exists()
    # A plan in memory without its cell's arms (read_source refuses such a file first).
    armless = PlanSource(replace(paper_plan, T_world_base={}), "box", None, {}, {})
    with pytest.raises(ConfigError, match="has no arms"):
        export_files(armless, "urdf")
