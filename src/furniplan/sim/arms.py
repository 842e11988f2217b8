"""UR arm geometry for the simulator: DH tables, link capsules and the vacuum tool.

Written from UR's published DH parameters, independent of ``furniplan.robot``,
so the MuJoCo replay checks the planner's kinematics rather than repeating them.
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
CUP_HEIGHT_M = 0.02
TOOL_SHAFT_RADIUS_M = 0.02
PEDESTAL_RADIUS_M = 0.1

JOINT_LIMIT_RAD = (2 * np.pi,) * 2 + (np.pi,) + (2 * np.pi,) * 3  # elbow ±π
JOINT_SPEED_RAD_S = np.pi


@dataclass(frozen=True)
class URGeometry:
    """One UR model's kinematics and the capsules that stand in for its links.

    d, a, alpha: (6,) standard DH parameters, metres / radians.
    shoulder_offset_m: how far the upper arm sits from the base axis, along the
        shoulder axis; elbow_offset_m: the forearm's further (negative) shift.
    radii_m: capsule radius per link 1..6 (shoulder, upper arm, forearm, wrists).
    tool_length_m, cup_radius_m: the vacuum tool on the flange.
    """

    name: str
    d: tuple[float, ...]
    a: tuple[float, ...]
    alpha: tuple[float, ...]
    shoulder_offset_m: float
    elbow_offset_m: float
    radii_m: tuple[float, ...]
    base_radius_m: float
    tool_length_m: float = TOOL_LENGTH_M
    cup_radius_m: float = CUP_RADIUS_M
    # arm → its tool as plan.json records it (arms without one carry the cup above).
    arm_tools: dict[str, dict[str, object]] = field(default_factory=dict)

    def link_capsules(
        self, link: int
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float]]:
        """Capsules (from, to, radius) of link 1..6 in its body frame.

        A link's body frame is the DH frame of the previous joint turned by the
        joint angle: z is the link's own joint axis.
        """
        d, a = self.d, self.a
        s = self.shoulder_offset_m
        se = s + self.elbow_offset_m
        r = self.radii_m
        p = np.array
        if link == 1:  # motor housing on the base, then the shoulder joint housing
            return [
                (p([0, 0, r[0]]), p([0, 0, d[0]]), r[0]),
                (p([0, 0, d[0]]), p([0, -s, d[0]]), r[0]),
            ]
        if link == 2:  # upper arm tube, offset along the shoulder axis
            return [(p([0, 0, s]), p([a[1], 0, s]), r[1])]
        if link == 3:  # elbow housing and forearm tube
            return [
                (p([0, 0, s]), p([0, 0, se]), r[1]),
                (p([0, 0, se]), p([a[2], 0, se]), r[2]),
            ]
        if link == 4:  # wrist 1 housing, along its own axis up to the wrist 2 axis
            return [(p([0, 0, se]), p([0, 0, d[3]]), r[3])]
        if link == 5:  # wrist 2 housing, along its axis up to the wrist 3 axis
            return [(p([0, 0, 0]), p([0, 0, d[4]]), r[4])]
        if link == 6:  # wrist 3 housing, ending at the flange
            return [(p([0, 0, 0]), p([0, 0, d[5] - r[5]]), r[5])]
        raise ValueError(f"link must be 1..6, got {link}")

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
        shoulder_offset_m=0.13585,
        elbow_offset_m=-0.1197,
        radii_m=(0.06, 0.054, 0.04, 0.04, 0.04, 0.0375),
        base_radius_m=0.075,
    ),
    "ur5e": URGeometry(
        "ur5e",
        d=(0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
        a=(0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
        alpha=_ALPHA,
        shoulder_offset_m=0.138,
        elbow_offset_m=-0.131,
        radii_m=(0.06, 0.054, 0.04, 0.04, 0.04, 0.0375),
        base_radius_m=0.075,
    ),
    "ur10": URGeometry(
        "ur10",
        d=(0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922),
        a=(0.0, -0.612, -0.5723, 0.0, 0.0, 0.0),
        alpha=_ALPHA,
        shoulder_offset_m=0.220941,
        elbow_offset_m=-0.1719,
        radii_m=(0.08, 0.075, 0.055, 0.048, 0.048, 0.045),
        base_radius_m=0.095,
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
