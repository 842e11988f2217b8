"""Whether friction holds a part in the jaws: both pads pressing with the data
sheet's grip force resist the part's weight and the insertion push (tangential)
and the weight's torque about the grasp axis (torsion), whatever the part's
orientation. A pad's torsional friction is μ F r_eff, r_eff the mean distance of
its contact from the contact's centre (the whole pad's, ``pad_r_eff``, before the
contact patch is known).

A pad bearing on a face off square to the grasp axis by θ (a taper the pads
conform to, ``pads.py``) presses it with F cos θ along the face's normal and
F sin θ along the face, which the contact's friction must carry: the grip holds
only while tan θ < μ, and what is left of each pad's friction cone,
F (μ cos θ − sin θ), is all that resists the weight, the push and the torque
(``slant_grip_n``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.part import Part
from furniplan.grasps.grasp_options import Friction
from furniplan.robot.tool import ParallelJawTool

G_M_S2 = 9.81


def weight_n(part: Part, friction: Friction) -> float:
    """The part's weight (N) at the holding model's density."""
    return part.volume_m3 * friction.density_kg_m3 * G_M_S2


def holds(
    part: Part,
    tool: ParallelJawTool,
    friction: Friction,
    lever: NDArray[np.float64],
    reasons: list[str],
) -> tuple[NDArray[np.bool_], bool]:
    """((n,) whether friction holds the part at each pair's lever arm (metres),
    whether it fails only by the torque at those levers). Why it fails is
    appended to ``reasons``."""
    mass = part.volume_m3 * friction.density_kg_m3
    weight = mass * G_M_S2
    grip = 2.0 * friction.mu * tool.grip_force_n  # two pads, each pressing grip_force_n
    if mass > tool.payload_kg:
        reasons.append(
            f"it weighs {mass:.1f} kg (at {friction.density_kg_m3:.0f} kg/m³), more than the "
            f"{tool.payload_kg:g} kg payload"
        )
        return np.zeros(len(lever), dtype=bool), False
    if weight + friction.push_n > grip:
        reasons.append(
            f"its weight {weight:.0f} N and the {friction.push_n:.0f} N insertion push exceed "
            f"the {grip:.0f} N of friction (μ = {friction.mu:g}, {tool.grip_force_n:.0f} N grip)"
        )
        return np.zeros(len(lever), dtype=bool), False
    r_eff = pad_r_eff(tool)
    ok = weight * lever <= grip * r_eff
    if not ok.any():
        reasons.append(
            f"its weight ({weight:.0f} N) turns it in the pads at every grasp: "
            f"{weight * lever.min():.2f} N·m at the nearest ({lever.min() * 1e3:.0f} mm from "
            f"its centre of mass), the pads hold {grip * r_eff:.2f} N·m"
        )
        return np.asarray(ok), True
    return np.asarray(ok), False


def slant_grip_n(
    tool: ParallelJawTool, friction: Friction, slant_deg: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n,) the friction force (N) both pads have left for the loads when the faces
    they bear on are off square to the grasp axis by up to ``slant_deg`` (n,): each
    pad's F (μ cos θ − sin θ), none once tan θ reaches μ (the part squeezes out)."""
    theta = np.radians(np.where(np.isfinite(slant_deg), slant_deg, 90.0))
    per_pad = tool.grip_force_n * (friction.mu * np.cos(theta) - np.sin(theta))
    return np.asarray(2.0 * np.maximum(per_pad, 0.0))


def pad_r_eff(tool: ParallelJawTool) -> float:
    """Torsional friction of a pad: μ F times the pads' mean distance from their centre."""
    u = (np.arange(8) + 0.5) / 8 - 0.5
    gu, gv = np.meshgrid(u * tool.pad_width_m, u * tool.pad_length_m)
    return float(np.hypot(gu, gv).mean())


def torque_limit(part: Part, tool: ParallelJawTool, friction: Friction) -> Callable[[float], bool]:
    """lever (m) → whether the pads' torsional friction holds the weight's torque."""
    weight = weight_n(part, friction)
    limit = 2.0 * friction.mu * tool.grip_force_n * pad_r_eff(tool)
    return lambda lever: weight * lever <= limit
