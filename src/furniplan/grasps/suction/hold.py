"""Whether a vacuum cup holds its part: the vacuum's pull on the cup's area against
the load the cup must carry, with a safety factor, as vacuum grippers are sized.

The cup pulls the part towards itself with at most F = Δp·A: Δp the vacuum below
the ambient pressure, A = π r² the cup's area. The load is the force f and the
moment τ (about the cup's centre) the cup must exert on the part, so that the part
follows the arm: against its weight, its acceleration and the fit's resistance to
the insertion push. The cup holds when

    S · (t + s/μ + p/r + q/(μ·2r/3)) ≤ F

t: f's pull along the cup's axis (pushing the part away from the cup costs nothing);
s: f's shear across the face, which only the lip's friction μ carries; p: the
moment that would peel the cup off the face (it pivots on the lip's rim, where the
vacuum resists with F·r); q: the moment about the cup's axis, which the lip's
friction carries at the disc's mean radius 2r/3; S: the safety factor. Adding the
four terms linearly is conservative: each alone may use the whole of F.

The load comes from the plan's own motion (``path_loads``): the part's acceleration
along its timed path, and the push at the end of its insertion. Without the motion
(``at rest``) it is the weight and the push alone: a path whose load at rest fits
is made to fit by slowing it down, for the acceleration's share shrinks with the
square of the time taken while the weight's stays."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from furniplan.robot.kinematics import ArmKinematics
from furniplan.robot.tool import VacuumTool

G_M_S2 = 9.81


@dataclass(frozen=True)
class SuctionHold:
    """The vacuum holding model.

    vacuum_kpa: the vacuum below ambient the ejector holds on a sealed face (60 kPa,
        the value cups are rated at). safety: the sizing factor S (1.5, the least
        makers advise). mu: the friction of the cup's lip on a coated board.
    carry_accel_m_s2: the bound on the part's acceleration while carried.
    push_n: the insertion push the cup delivers at the end of the finishing path.
    """

    vacuum_kpa: float = 60.0
    safety: float = 1.5
    mu: float = 0.5
    carry_accel_m_s2: float = 2.0
    push_n: float = 20.0

    def pull_n(self, tool: VacuumTool) -> float:
        """F = Δp·A: the most the cup pulls, newtons."""
        return self.vacuum_kpa * 1e3 * math.pi * tool.cup_radius_m**2


DEFAULT_HOLD = SuctionHold()


def hold_at(vacuum_kpa: float | None) -> SuctionHold | None:
    """The holding model at ``vacuum_kpa`` (``--vacuum``); None for None, no limit."""
    return None if vacuum_kpa is None else replace(DEFAULT_HOLD, vacuum_kpa=vacuum_kpa)


@dataclass(frozen=True)
class CupLoad:
    """How much of the cup's pull a load uses: ``ratio`` ≤ 1 holds."""

    ratio: float
    need_n: float  # S times the load in newtons of pull
    pull_n: float  # F

    def text(self, tool: VacuumTool, hold: SuctionHold, what: str) -> str:
        return (
            f"the {tool.label} pulls {self.pull_n:.0f} N at {hold.vacuum_kpa:g} kPa, and "
            f"{what} needs {self.need_n:.0f} N (safety factor {hold.safety:g})"
        )


def cup_load(
    tool: VacuumTool,
    hold: SuctionHold,
    T_world_tcp: NDArray[np.float64],
    com_tcp: NDArray[np.float64],
    force_world: NDArray[np.float64],
) -> CupLoad:
    """The load of exerting ``force_world`` (3,), newtons in the world frame, on a part
    whose centre of mass is ``com_tcp`` (3,) in the TCP frame (z into the part), the
    TCP at ``T_world_tcp`` (4, 4): m (a + g) to carry a part of mass m at acceleration
    a, plus the push the cup delivers at the end of an insertion."""
    T = np.asarray(T_world_tcp, dtype=float)[None]
    loads = cup_loads(tool, hold, T, com_tcp, np.asarray(force_world, dtype=float)[None])
    return loads.at(0)


@dataclass(frozen=True)
class CupLoads:
    """``CupLoad`` at each of k samples, as arrays (k,)."""

    ratio: NDArray[np.float64]
    need_n: NDArray[np.float64]
    pull_n: float

    def at(self, k: int) -> CupLoad:
        return CupLoad(float(self.ratio[k]), float(self.need_n[k]), self.pull_n)


def cup_loads(
    tool: VacuumTool,
    hold: SuctionHold,
    T_world_tcp: NDArray[np.float64],
    com_tcp: NDArray[np.float64],
    forces_world: NDArray[np.float64],
) -> CupLoads:
    """``cup_load`` at k samples at once: the TCP at ``T_world_tcp`` (k, 4, 4), the
    forces ``forces_world`` (k, 3), the centre of mass ``com_tcp`` (3,) the same."""
    R = np.asarray(T_world_tcp, dtype=float)[:, :3, :3]
    # Each sample's R.T @ f as a matrix times a vector, as one sample alone computes it.
    f = np.matmul(R.transpose(0, 2, 1), np.asarray(forces_world, dtype=float)[:, :, None])
    com = np.asarray(com_tcp, dtype=float)
    need = hold.safety * _load(hold, f[:, :, 0], com, tool.cup_radius_m)
    pull = hold.pull_n(tool)
    return CupLoads(need / pull, need, pull)


def _load(
    hold: SuctionHold, f: NDArray[np.float64], com: NDArray[np.float64], r: float
) -> NDArray[np.float64]:
    """t + s/μ + p/r + q/(μ·2r/3) of each force ``f`` (k, 3) (TCP frame) acting through
    the centre of mass ``com`` (3,): the moment about the cup's centre is com × f."""
    tau = np.cross(com, f)
    pull = np.maximum(0.0, -f[:, 2])  # f along −z draws the part towards the cup
    shear = np.hypot(f[:, 0], f[:, 1])
    peel = np.hypot(tau[:, 0], tau[:, 1])
    twist = np.abs(tau[:, 2])
    return pull + shear / hold.mu + peel / r + twist / (hold.mu * 2.0 * r / 3.0)


@dataclass(frozen=True)
class CarriedPart:
    """What the cup carries: the part's mass and its centre of mass in the TCP frame."""

    mass_kg: float
    com_tcp: NDArray[np.float64]


def path_loads(
    kin: ArmKinematics,
    tool: VacuumTool,
    hold: SuctionHold,
    part: CarriedPart,
    timed: tuple[NDArray[np.float64], NDArray[np.float64]],
    push_n: float = 0.0,
) -> tuple[CupLoads, CupLoads]:
    """The cup's load at each sample of the timed joint path ``timed`` (times (k,),
    q (k, 6)): at rest, and moving (the part's acceleration from its centre of mass
    along the samples). ``push_n``: the push at the last sample, along the part's
    last motion (an insertion's end)."""
    times, q = timed
    T_tcp = np.asarray(kin.tcp(q), dtype=float).reshape(-1, 4, 4)
    com = T_tcp[:, :3, :3] @ part.com_tcp + T_tcp[:, :3, 3]
    accel = np.zeros_like(com)
    if len(times) >= 3:
        accel = np.gradient(np.gradient(com, times, axis=0), times, axis=0)
    rest = np.tile([0.0, 0.0, part.mass_kg * G_M_S2], (len(com), 1))
    if push_n > 0.0 and len(com) >= 2:
        last = com[-1] - com[-2]
        rest[-1] += push_n * last / max(float(np.linalg.norm(last)), 1e-12)
    moving = rest + part.mass_kg * accel

    return (
        cup_loads(tool, hold, T_tcp, part.com_tcp, rest),
        cup_loads(tool, hold, T_tcp, part.com_tcp, moving),
    )
