"""``ArmModel``: the fixed data of one Universal Robots arm model.

Kinematics use the standard (Denavit-Hartenberg) UR parameters published by
Universal Robots ("DH parameters for calculations of kinematics and dynamics"),
the same numbers ``ur_analytic_ik`` is built with. The base frame is the DH
base frame: z up along joint 1, and at zero joint angles the arm stretches out
along -x. (The UR controller's "base" frame is this frame turned by pi about z.)

Joint limits: every joint turns +-2 pi, except the elbow, limited to +-pi as in
Universal Robots' ``ur_description`` package: beyond pi the forearm folds into
the upper arm and the shoulder.

The collision sizes (radii of the joint housings and tubes, tube offsets along
the joint axes) are measured from the UR meshes and data sheets to about 5 mm;
they describe three families: UR3 size, UR5 size and UR10/UR16 size.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.errors import ConfigError

_PI = float(np.pi)
_DEG = _PI / 180.0


@dataclass(frozen=True)
class LinkSizes:
    """Collision sizes of one arm family, metres.

    base_radius: the fixed base housing.
    shoulder_radius: joint 1 and joint 2 housings.
    elbow_radius: joint 3 housing.
    upper_arm_radius, forearm_radius: the two tubes.
    wrist_radius: the three wrist housings.
    shoulder_offset: distance along the joint 2 axis from the base axis to the
        upper-arm tube's centre line.
    elbow_offset: distance along the joint 3 axis from the upper-arm tube to
        the forearm tube (negative: back towards the base axis).
    """

    base_radius: float
    shoulder_radius: float
    elbow_radius: float
    upper_arm_radius: float
    forearm_radius: float
    wrist_radius: float
    shoulder_offset: float
    elbow_offset: float


@dataclass(frozen=True, eq=False)
class ArmModel:
    """One UR arm model.

    name: ``ur_analytic_ik`` module name ("ur5", "ur10e", ...).
    d1, a2, a3, d4, d5, d6: DH lengths, metres (a2, a3 negative as in UR's table).
    lower_rad, upper_rad: (6,) float, joint position limits.
    max_speed_rad_s: (6,) float, joint speed limits from the data sheet.
    max_accel_rad_s2: (6,) float, joint acceleration limits used for timing
        (conservative; the controller allows more).
    nominal_reach_m: the data-sheet reach.
    sizes: collision sizes of the links.
    payload_kg: the data-sheet payload (at the flange, tool included).
    max_tool_speed_m_s: a cap on the TCP's speed in every motion (a cell's), or
        None: only the joints' speeds and the straight tool lines' own speeds bind.
    """

    name: str
    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float
    lower_rad: NDArray[np.float64]
    upper_rad: NDArray[np.float64]
    max_speed_rad_s: NDArray[np.float64]
    max_accel_rad_s2: NDArray[np.float64]
    nominal_reach_m: float
    sizes: LinkSizes
    payload_kg: float = 0.0
    max_tool_speed_m_s: float | None = None

    @property
    def dh_d(self) -> NDArray[np.float64]:
        """(6,) float, DH offsets d_i along z_{i-1}, metres."""
        return np.array([self.d1, 0.0, 0.0, self.d4, self.d5, self.d6])

    @property
    def dh_a(self) -> NDArray[np.float64]:
        """(6,) float, DH lengths a_i along x_i, metres."""
        return np.array([0.0, self.a2, self.a3, 0.0, 0.0, 0.0])

    @property
    def dh_alpha(self) -> NDArray[np.float64]:
        """(6,) float, DH twists alpha_i about x_i, radians."""
        return np.array([_PI / 2, 0.0, 0.0, _PI / 2, -_PI / 2, 0.0])

    @property
    def shoulder_height_m(self) -> float:
        """Height of the shoulder (joint 2 axis) above the base frame."""
        return self.d1

    def reach_m(self, tool_length_m: float = 0.0) -> float:
        """Largest distance from the shoulder centre (0, 0, d1) to the point on
        the flange axis ``tool_length_m`` beyond the flange (0: the flange centre).

        The shoulder-to-wrist-1 vector (length up to |a2| + |a3|), the wrist 2
        offset d5 and the in-plane part of the flange offset e = d6 + tool all
        align in the arm's plane; d4 and the rest of e stand across it. With
        phi the flange axis' tilt out of the plane, the squared reach is
        (|a2| + |a3| + sqrt(d5^2 + e^2 cos^2 phi))^2 + (d4 + e sin phi)^2,
        maximised over phi.
        """
        along, e = abs(self.a2) + abs(self.a3), self.d6 + tool_length_m

        def reach(phi: NDArray[np.float64]) -> NDArray[np.float64]:
            inplane = along + np.sqrt(self.d5**2 + (e * np.cos(phi)) ** 2)
            return np.hypot(inplane, self.d4 + e * np.sin(phi))

        phi = np.linspace(0.0, _PI / 2, 4097)
        best = int(np.argmax(reach(phi)))
        fine = np.linspace(phi[max(best - 1, 0)], phi[min(best + 1, phi.size - 1)], 4097)
        return float(np.max(reach(fine)))

    @property
    def dh_table(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """(d, a, alpha), each six floats: the standard DH table (metres, radians)."""
        return (
            tuple(self.dh_d.tolist()),
            tuple(self.dh_a.tolist()),
            tuple(self.dh_alpha.tolist()),
        )

    def with_limits(self, lower_rad: ArrayLike, upper_rad: ArrayLike) -> ArmModel:
        """This model with joint limits ``lower_rad``, ``upper_rad`` (6,) each, which must
        lie within the maker's (narrower limits of a cell). Raises ``ConfigError``."""
        lo = np.array(lower_rad, dtype=float).reshape(6)
        hi = np.array(upper_rad, dtype=float).reshape(6)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
            raise ConfigError(f"{self.name}: joint limits need lower < upper for every joint")
        if np.any(lo < self.lower_rad - 1e-9) or np.any(hi > self.upper_rad + 1e-9):
            raise ConfigError(f"{self.name}: joint limits beyond the maker's")
        lo.setflags(write=False)
        hi.setflags(write=False)
        return replace(self, lower_rad=lo, upper_rad=hi)

    def with_speeds(
        self,
        speed_rad_s: ArrayLike | None = None,
        accel_rad_s2: ArrayLike | None = None,
        tool_speed_m_s: float | None = None,
    ) -> ArmModel:
        """This model with a cell's joint speed limits ``speed_rad_s`` (6,), within the
        maker's, joint accelerations ``accel_rad_s2`` (6,) and a TCP speed cap, each
        above 0; None keeps the model's. Raises ``ConfigError`` naming the limit."""
        out = self
        if speed_rad_s is not None:
            v = _positive(speed_rad_s, "joint speeds")
            if np.any(v > arm_model(self.name).max_speed_rad_s + 1e-9):
                raise ConfigError(f"{self.name}: joint speeds beyond the maker's")
            out = replace(out, max_speed_rad_s=v)
        if accel_rad_s2 is not None:
            out = replace(out, max_accel_rad_s2=_positive(accel_rad_s2, "joint accelerations"))
        if tool_speed_m_s is not None:
            if not (np.isfinite(tool_speed_m_s) and tool_speed_m_s > 0.0):
                raise ConfigError(f"{self.name}: a tool speed is above 0")
            out = replace(out, max_tool_speed_m_s=float(tool_speed_m_s))
        return out

    @property
    def has_maker_speeds(self) -> bool:
        """Whether the speed and acceleration limits are the maker's (the timing's
        defaults) and no TCP speed cap is set."""
        maker = arm_model(self.name)
        return bool(
            np.array_equal(self.max_speed_rad_s, maker.max_speed_rad_s)
            and np.array_equal(self.max_accel_rad_s2, maker.max_accel_rad_s2)
            and self.max_tool_speed_m_s is None
        )

    @property
    def has_maker_limits(self) -> bool:
        """Whether the joint limits are the maker's (no narrower ones set)."""
        maker = arm_model(self.name)
        return bool(
            np.array_equal(self.lower_rad, maker.lower_rad)
            and np.array_equal(self.upper_rad, maker.upper_rad)
        )

    def within_limits(self, q: NDArray[np.float64], tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether joint vectors lie within the limits. q: (..., 6) -> (...) bool."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower_rad - tol) & (q <= self.upper_rad + tol), axis=-1)


def _positive(values: ArrayLike, what: str) -> NDArray[np.float64]:
    """(6,) read-only floats, each finite and above 0; else ``ConfigError``."""
    out = np.array(values, dtype=float).reshape(6)
    if not (np.all(np.isfinite(out)) and np.all(out > 0.0)):
        raise ConfigError(f"{what} are above 0 for every joint")
    out.setflags(write=False)
    return out


_UR3_SIZES = LinkSizes(0.064, 0.046, 0.045, 0.038, 0.032, 0.032, 0.1198, -0.0925)
_UR3E_SIZES = LinkSizes(0.064, 0.046, 0.045, 0.038, 0.032, 0.032, 0.1200, -0.0930)
_UR5_SIZES = LinkSizes(0.075, 0.0625, 0.055, 0.054, 0.046, 0.045, 0.13585, -0.1197)
_UR5E_SIZES = LinkSizes(0.076, 0.0625, 0.055, 0.054, 0.046, 0.045, 0.1380, -0.1310)
_UR10_SIZES = LinkSizes(0.095, 0.075, 0.065, 0.064, 0.054, 0.048, 0.220941, -0.1719)
_UR10E_SIZES = LinkSizes(0.095, 0.075, 0.065, 0.064, 0.054, 0.048, 0.1760, -0.1370)

# name: (d1, a2, a3, d4, d5, d6), speeds in deg/s per joint, data-sheet reach, sizes.
# The one DH table of furniplan: the planner, the simulator (``sim/arms.py``) and the
# exports all take their numbers from here.
_TABLE: dict[str, tuple[tuple[float, ...], tuple[float, ...], float, LinkSizes]] = {
    "ur3": (
        (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
        (180, 180, 180, 360, 360, 360),
        0.500,
        _UR3_SIZES,
    ),
    "ur3e": (
        (0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
        (180, 180, 180, 360, 360, 360),
        0.500,
        _UR3E_SIZES,
    ),
    "ur5": (
        (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
        (180, 180, 180, 180, 180, 180),
        0.850,
        _UR5_SIZES,
    ),
    "ur5e": (
        (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
        (180, 180, 180, 180, 180, 180),
        0.850,
        _UR5E_SIZES,
    ),
    "ur7e": (
        (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
        (180, 180, 180, 180, 180, 180),
        0.850,
        _UR5E_SIZES,
    ),
    "ur10": (
        (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
        (120, 120, 180, 180, 180, 180),
        1.300,
        _UR10_SIZES,
    ),
    "ur10e": (
        (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
        (120, 120, 180, 180, 180, 180),
        1.300,
        _UR10E_SIZES,
    ),
    "ur12e": (
        (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
        (120, 120, 180, 180, 180, 180),
        1.300,
        _UR10E_SIZES,
    ),
    "ur16e": (
        (0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655),
        (120, 120, 180, 180, 180, 180),
        0.900,
        _UR10E_SIZES,
    ),
}

ARM_NAMES: tuple[str, ...] = tuple(_TABLE)

# The data-sheet payloads, kg (the UR10e's since 2023: 12.5 kg).
PAYLOAD_KG: dict[str, float] = {
    "ur3": 3.0,
    "ur3e": 3.0,
    "ur5": 5.0,
    "ur5e": 5.0,
    "ur7e": 7.5,
    "ur10": 10.0,
    "ur10e": 12.5,
    "ur12e": 12.0,
    "ur16e": 16.0,
}

# Used for timing only; well below what UR controllers allow, so timed
# trajectories are safe to execute as planned.
_ACCEL_RAD_S2 = 4.0


def arm_model(name: str) -> ArmModel:
    """The ``ArmModel`` called ``name`` (case-insensitive). Raises ``ConfigError``."""
    key = name.strip().lower()
    if key not in _TABLE:
        raise ConfigError(f"unknown arm model {name!r}; valid arm models: {', '.join(ARM_NAMES)}")
    (d1, a2, a3, d4, d5, d6), speeds_deg, reach, sizes = _TABLE[key]
    upper = np.full(6, 2.0 * _PI)
    upper[2] = _PI
    speeds = np.asarray(speeds_deg, dtype=float) * _DEG
    arrays = [-upper, upper, speeds, np.full(6, _ACCEL_RAD_S2)]
    for array in arrays:
        array.setflags(write=False)
    return ArmModel(
        name=key,
        d1=d1,
        a2=a2,
        a3=a3,
        d4=d4,
        d5=d5,
        d6=d6,
        lower_rad=arrays[0],
        upper_rad=arrays[1],
        max_speed_rad_s=arrays[2],
        max_accel_rad_s2=arrays[3],
        nominal_reach_m=reach,
        sizes=sizes,
        payload_kg=PAYLOAD_KG[key],
    )
