"""``VacuumTool``: the suction gripper on each arm's flange.

A straight tube along the flange z axis ending in one suction cup. The tool
centre point (TCP) is the centre of the cup face, on the flange axis, with the
flange's orientation: the TCP z axis points out of the cup, into the part it
holds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import ConfigError


@dataclass(frozen=True)
class VacuumTool:
    """A vacuum gripper, metres.

    length_m: flange to cup face, along the flange z axis.
    cup_diameter_m: outer diameter of the suction cup. 30 mm by default, so the
        cup also fits on table legs and trims (a 50 mm cup needs a 56 mm flat
        disc; a 40 mm leg would have no grasp).
    cup_height_m: height of the cup (its compliant bellows) at the tool's end.
    body_diameter_m: diameter of the tube between flange and cup.
    """

    length_m: float = 0.12
    cup_diameter_m: float = 0.03
    cup_height_m: float = 0.02
    body_diameter_m: float = 0.04

    def __post_init__(self) -> None:
        if not (0.0 < self.cup_height_m < self.length_m):
            raise ConfigError(
                f"vacuum tool: cup height {self.cup_height_m} m must be positive and "
                f"shorter than the tool ({self.length_m} m)"
            )
        if self.cup_diameter_m <= 0.0 or self.body_diameter_m <= 0.0:
            raise ConfigError("vacuum tool: cup and body diameters must be positive")

    @property
    def cup_radius_m(self) -> float:
        return 0.5 * self.cup_diameter_m

    @property
    def T_flange_tcp(self) -> NDArray[np.float64]:
        """(4, 4) float, the TCP (cup face centre) in the flange frame."""
        T = np.eye(4)
        T[2, 3] = self.length_m
        return T

    def collision_cylinders(self) -> tuple[tuple[str, float, float, float], ...]:
        """The tool's shape as cylinders along the flange z axis.

        Returns ``(name, radius_m, z_start_m, z_end_m)`` per cylinder, z in the
        flange frame: the tube, then the cup whose end face is the TCP.
        """
        z_cup = self.length_m - self.cup_height_m
        return (
            ("tool_body", 0.5 * self.body_diameter_m, 0.0, z_cup),
            ("tool_cup", self.cup_radius_m, z_cup, self.length_m),
        )
