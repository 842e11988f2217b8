"""The optional parts of an arm in a cell file: its speed and acceleration limits
(``limits``) and its tool changer (``tool_changer``), each read and checked with the
field named in every error (``arms.A.tool_changer.stand_m``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from furniplan.robot.arm import ArmModel, arm_model
from furniplan.robot.tool_specs import make_tool
from furniplan.robot.workcell import ToolChanger

_FLANGE_DOWN = np.diag([1.0, -1.0, -1.0, 1.0])  # the flange's z axis pointing down

Masses = list[tuple[str, float, str]]
"""(tool spec, mass kg, the field that gives it), as the reader collects them."""


class Reader(Protocol):
    """What these readers use of the cell file's reader: its errors and its tool list."""

    def fail(self, where: str, text: str) -> Exception: ...

    def tools(
        self, at: str, items: list[Any] | None, payload: float, model: ArmModel
    ) -> tuple[tuple[str, ...] | None, Masses]: ...


def speed_limits(reader: Reader, at: str, d: Mapping[str, Any], model: ArmModel) -> ArmModel:
    """``model`` with the speed and acceleration limits ``d`` gives (degrees per second,
    per second squared; the tool tip's speed in m/s)."""
    maker = arm_model(model.name)
    speeds = d.get("joint_speed_deg_s")
    if speeds is not None:
        v = np.radians([float(x) for x in speeds])
        if np.any(v <= 0.0) or np.any(v > maker.max_speed_rad_s + 1e-9):
            top = ", ".join(f"{math.degrees(x):.0f}" for x in maker.max_speed_rad_s)
            raise reader.fail(
                f"{at}.joint_speed_deg_s", "each joint's speed above 0 and at most the "
                f"{model.name.upper()}'s: {top} deg/s"
            )  # fmt: skip
        model = model.with_speeds(speed_rad_s=v)
    accels = d.get("joint_accel_deg_s2")
    if accels is not None:
        a = np.radians([float(x) for x in accels])
        if np.any(a <= 0.0):
            raise reader.fail(f"{at}.joint_accel_deg_s2", "each joint's acceleration above 0")
        model = model.with_speeds(accel_rad_s2=a)
    if "tool_speed_m_s" in d:
        tool_speed = float(d["tool_speed_m_s"])
        if tool_speed <= 0.0:
            raise reader.fail(f"{at}.tool_speed_m_s", f"{tool_speed} m/s: a speed above 0")
        model = model.with_speeds(tool_speed_m_s=tool_speed)
    return model


def tool_changer(
    reader: Reader,
    at: str,
    d: Mapping[str, Any],
    payload: float,
    mounted: tuple[ArmModel, np.ndarray],
) -> tuple[ToolChanger, Masses]:
    """The arm's tool changer ``d``: its tools (each within the arm's ``payload``), the
    change's time, and a dock the arm's flange reaches pointing down, its tools hanging
    above the work surface; ``mounted``: the arm's model and (4, 4) base pose."""
    model, T_world_base = mounted
    specs, masses = reader.tools(at, d["tools"], payload, model)
    assert specs is not None  # the schema asks for one tool at least
    change_s = float(d["change_s"])
    if change_s <= 0.0:
        raise reader.fail(f"{at}.change_s", f"{change_s} s: a change takes some time")
    stand = np.array([float(v) for v in d["stand_m"]])
    yaw = math.radians(float(d.get("yaw_deg", 0.0)))
    T_dock = np.eye(4)
    T_dock[:3, :3] = [[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0],
                      [0.0, 0.0, 1.0]]  # fmt: skip
    T_dock[:3, 3] = stand
    T_dock = T_dock @ _FLANGE_DOWN
    longest = max(make_tool(spec).length_m for spec in specs)
    if stand[2] - longest < 0.0:
        raise reader.fail(
            f"{at}.stand_m[2]", f"{stand[2]} m: the tools hanging from the dock (up to "
            f"{longest:.3f} m long) would reach below the work surface (z = 0), where no "
            "arm may go"
        )  # fmt: skip
    from furniplan.robot.kinematics import ArmKinematics  # only for a cell with a changer

    if not ArmKinematics(model, T_world_base, np.eye(4)).ik(T_dock):
        shoulder = T_world_base @ np.array([0.0, 0.0, model.d1, 1.0])
        far = float(np.linalg.norm(stand - shoulder[:3]))
        raise reader.fail(
            f"{at}.stand_m", f"out of reach of the arm ({model.name.upper()}): its flange "
            f"cannot dock there pointing down, within its joint limits (the dock is "
            f"{far:.3f} m from its shoulder; the flange reaches {model.reach_m():.3f} m)"
        )  # fmt: skip
    lock_out = int(d.get("lock_out", 2))
    return ToolChanger(T_dock, specs, change_s, lock_out), masses
