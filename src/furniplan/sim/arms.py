"""UR arm kinematics for the simulator: DH tables, and the tool each arm carries.

Written from UR's published DH parameters, independent of ``furniplan.robot``,
so the MuJoCo replay checks the planner's kinematics rather than repeating them.
The shapes the arms collide by are the planner's own (``arm_body.py``): an arm
has no mesh, only its collision model, and one model of each arm and tool serves
both.
Joint convention: UR controller / ur_analytic_ik, q = 0 is the arm stretched
horizontally along the base's -x axis; the base frame sits on the mounting face.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import ConfigError

TOOL_LENGTH_M = 0.12  # flange to cup face, along the flange z axis
CUP_RADIUS_M = 0.015  # the default vacuum tool: a 30 mm cup

JOINT_LIMIT_RAD = (2 * np.pi,) * 2 + (np.pi,) + (2 * np.pi,) * 3  # elbow ±π
JOINT_SPEED_RAD_S = np.pi


@dataclass(frozen=True)
class URGeometry:
    """One UR model's kinematics, and the tools on its arms.

    name: the model ("ur5", ...); d, a, alpha: (6,) standard DH parameters, metres /
        radians. tool_length_m, cup_radius_m: the vacuum tool of arms not in
        ``arm_tools``; arm_tools: arm → its tool as plan.json records it.
    """

    name: str
    d: tuple[float, ...]
    a: tuple[float, ...]
    alpha: tuple[float, ...]
    tool_length_m: float = TOOL_LENGTH_M
    cup_radius_m: float = CUP_RADIUS_M
    arm_tools: dict[str, dict[str, object]] = field(default_factory=dict)

    def joint_offset(self, i: int) -> NDArray[np.float64]:
        """(4, 4) fixed transform Tz(d_i) Tx(a_i) Rx(alpha_i) after joint i (0-based)."""
        ca, sa = np.cos(self.alpha[i]), np.sin(self.alpha[i])
        return np.array(
            [
                [1.0, 0.0, 0.0, self.a[i]],
                [0.0, ca, -sa, 0.0],
                [0.0, sa, ca, self.d[i]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )


_HALF_PI = np.pi / 2
_ALPHA = (_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI, 0.0)

UR_MODELS: dict[str, URGeometry] = {
    "ur5": URGeometry(
        "ur5",
        d=(0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823),
        a=(0.0, -0.425, -0.39225, 0.0, 0.0, 0.0),
        alpha=_ALPHA,
    ),
    "ur5e": URGeometry(
        "ur5e",
        d=(0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
        a=(0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
        alpha=_ALPHA,
    ),
    "ur10": URGeometry(
        "ur10",
        d=(0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922),
        a=(0.0, -0.612, -0.5723, 0.0, 0.0, 0.0),
        alpha=_ALPHA,
    ),
}


def ur_geometry(
    arm_model: str,
    tool_length_m: float = TOOL_LENGTH_M,
    cup_diameter_m: float = 2 * CUP_RADIUS_M,
    tools: dict[str, dict[str, object]] | None = None,
) -> URGeometry:
    """The geometry of ``arm_model`` with that tool; the error lists the models known."""
    try:
        model = UR_MODELS[arm_model.lower()]
    except KeyError:
        raise ConfigError(
            f"no simulator model for arm {arm_model!r}; known: {', '.join(UR_MODELS)}"
        ) from None
    return replace(
        model,
        tool_length_m=tool_length_m,
        cup_radius_m=0.5 * cup_diameter_m,
        arm_tools=dict(tools or {}),
    )
