"""The tools on the arms' flanges: a suction cup and Robotiq parallel-jaw grippers.

Every tool offers the same small interface (``Tool``): its name and kind, the
tool centre point in the flange frame, its length, its collision shapes as
primitives in the flange frame, the names of the shapes that touch the part
it holds, and ``with_opening`` for the jaws' opening.

``VacuumTool``: a straight tube along the flange z axis ending in one suction
cup; the TCP is the centre of the cup face, z pointing into the part.

``ParallelJawTool``: a palm (the gripper body and coupling) on the flange, two
fingers ending in pads. The TCP lies midway between the pads at the pads'
centre; its x axis is the grasp axis (from one pad to the other) and its z
axis the approach direction (flange z). Sizes are the maker's, rounded from
the Robotiq 2F-85 / 2F-140 instruction manual (specifications and dimensional
drawings): stroke, grip force, payload, pad size, flange-to-fingertip length.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.errors import ConfigError

# How far the pads stand proud of the finger links: the links above a pad keep
# this far off the gripped faces.
PAD_PROUD_M = 0.003


@dataclass(frozen=True, eq=False)
class ToolShape:
    """One collision primitive of a tool, in the flange frame.

    kind: "cylinder" or "capsule" (``radius_m``, ``half_length_m`` along the
        shape's local z) or "box" (``half_extents_m`` (3,)).
    T_flange_shape: (4, 4) float, the shape's frame in the flange frame.
    """

    name: str
    kind: str
    T_flange_shape: NDArray[np.float64]
    radius_m: float = 0.0
    half_length_m: float = 0.0
    half_extents_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))


class Tool(Protocol):
    """What the planner, the arm model, the outputs and the simulator need of a tool."""

    @property
    def name(self) -> str: ...

    @property
    def kind(self) -> str: ...  # "suction" | "parallel"

    @property
    def label(self) -> str: ...

    @property
    def spec(self) -> str: ...  # as ``--tool`` names it: "suction:30", "2f85"

    @property
    def length_m(self) -> float: ...

    @property
    def T_flange_tcp(self) -> NDArray[np.float64]: ...

    @property
    def opening_m(self) -> float: ...

    @property
    def contact_shapes(self) -> tuple[str, ...]: ...

    def collision_shapes(self) -> tuple[ToolShape, ...]: ...

    def with_opening(self, width_m: float, grip_m: float | None = None) -> Tool: ...

    def to_dict(self) -> dict[str, object]: ...


def _along_z(name: str, radius: float, z0: float, z1: float) -> ToolShape:
    T = np.eye(4)
    T[2, 3] = 0.5 * (z0 + z1)
    return ToolShape(name, "cylinder", T, radius_m=radius, half_length_m=0.5 * (z1 - z0))


def _box(name: str, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> ToolShape:
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    T = np.eye(4)
    T[:3, 3] = 0.5 * (lo_a + hi_a)
    return ToolShape(name, "box", T, half_extents_m=0.5 * (hi_a - lo_a))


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

    length_m: float = TOOL_LENGTH_M
    cup_diameter_m: float = CUP_DIAMETER_M
    cup_height_m: float = 0.02
    body_diameter_m: float = 0.04

    name = "suction"
    kind = "suction"
    opening_m = 0.0
    contact_shapes = ("tool_cup",)

    def __post_init__(self) -> None:
        if not (0.0 < self.cup_height_m < self.length_m):
            raise ConfigError(
                f"vacuum tool: cup height {self.cup_height_m} m must be positive and "
                f"shorter than the tool ({self.length_m} m)"
            )
        if self.cup_diameter_m <= 0.0 or self.body_diameter_m <= 0.0:
            raise ConfigError("vacuum tool: cup and body diameters must be positive")

    @property
    def label(self) -> str:
        return f"{self.cup_diameter_m * 1e3:.0f} mm cup"

    @property
    def spec(self) -> str:
        return f"suction:{self.cup_diameter_m * 1e3:g}"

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
        """The tool's shape as ``(name, radius_m, z_start_m, z_end_m)`` cylinders along
        the flange z axis: the tube, then the cup whose end face is the TCP."""
        z_cup = self.length_m - self.cup_height_m
        return (
            ("tool_body", 0.5 * self.body_diameter_m, 0.0, z_cup),
            ("tool_cup", self.cup_radius_m, z_cup, self.length_m),
        )

    def collision_shapes(self) -> tuple[ToolShape, ...]:
        return tuple(_along_z(n, r, z0, z1) for n, r, z0, z1 in self.collision_cylinders())

    def with_opening(self, width_m: float, grip_m: float | None = None) -> VacuumTool:
        """A cup has no jaws: the same tool."""
        return self

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "kind": self.kind,
            "length_m": self.length_m,
            "cup_diameter_m": self.cup_diameter_m,
        }


@dataclass(frozen=True)
class ParallelJawTool:
    """A two-finger parallel gripper, metres, newtons, kilograms.

    stroke_m: largest opening between the pads.
    grip_force_n: the largest grip force of the data sheet (each pad presses
        this hard on the part).
    payload_kg: the maker's rated payload.
    length_m: flange to the TCP (the pads' centre), along the flange z axis.
    pad_width_m: pad size across the grasp axis (TCP y); pad_length_m: along
        the approach (TCP z); finger_thickness_m: along the grasp axis.
    palm_m: (x, y) size of the palm; palm_depth_m: flange to the palm's face.
    opening_m: the distance between the pads as modelled.
    grip_m: when set, each finger spans its travel from this width out to
        ``opening_m`` (the space it sweeps while opening and closing on a part).
    open_margin_m: how much wider than the part the jaws open to approach and
        release it (on each side).
    """

    name: str
    label: str
    stroke_m: float
    grip_force_n: float
    payload_kg: float
    length_m: float
    pad_width_m: float
    pad_length_m: float
    finger_thickness_m: float
    palm_m: tuple[float, float]
    palm_depth_m: float
    opening_m: float = 0.0
    grip_m: float | None = None
    open_margin_m: float = 0.005

    kind = "parallel"
    contact_shapes = ("tool_pad_l", "tool_pad_r")

    def __post_init__(self) -> None:
        if not 0.0 <= self.opening_m <= self.stroke_m + 1e-9:
            raise ConfigError(
                f"{self.label}: opening {self.opening_m * 1e3:.1f} mm outside its stroke "
                f"0–{self.stroke_m * 1e3:.0f} mm"
            )
        if self.palm_depth_m >= self.length_m - 0.5 * self.pad_length_m:
            raise ConfigError(f"{self.label}: the palm reaches past the pads")

    @property
    def T_flange_tcp(self) -> NDArray[np.float64]:
        """(4, 4) float, the TCP (midway between the pads' centres) in the flange frame."""
        T = np.eye(4)
        T[2, 3] = self.length_m
        return T

    @property
    def tip_m(self) -> float:
        """Flange to the fingertips."""
        return self.length_m + 0.5 * self.pad_length_m

    @property
    def spec(self) -> str:
        return self.name

    @property
    def max_width_m(self) -> float:
        """The widest part the jaws grip and still open around by ``open_margin_m``."""
        return self.stroke_m - 2.0 * self.open_margin_m

    def approach_width_m(self, grip_m: float) -> float:
        """How far the jaws open around a part ``grip_m`` wide."""
        return min(grip_m + 2.0 * self.open_margin_m, self.stroke_m)

    def with_opening(self, width_m: float, grip_m: float | None = None) -> ParallelJawTool:
        """The tool with its pads ``width_m`` apart; with ``grip_m``, each finger
        spans its travel between ``grip_m`` and ``width_m``."""
        return replace(self, opening_m=float(min(width_m, self.stroke_m)), grip_m=grip_m)

    def for_grip(self, grip_m: float) -> ParallelJawTool:
        """The fingers over all the widths they take holding a part ``grip_m`` wide:
        open to approach, closed on it, open again to let go."""
        return self.with_opening(self.approach_width_m(grip_m), grip_m)

    def collision_shapes(self) -> tuple[ToolShape, ...]:
        """Palm, then per side a finger link and its pad (boxes, flange frame)."""
        px, py = 0.5 * self.palm_m[0], 0.5 * self.palm_m[1]
        shapes = [_box("tool_palm", (-px, -py, 0.0), (px, py, self.palm_depth_m))]
        inner = 0.5 * (self.opening_m if self.grip_m is None else min(self.grip_m, self.opening_m))
        outer = 0.5 * self.opening_m + self.finger_thickness_m
        hw = 0.5 * self.pad_width_m
        pad_top = self.length_m - 0.5 * self.pad_length_m
        for side, s in (("l", -1.0), ("r", 1.0)):
            link = (inner + PAD_PROUD_M, outer)
            pad = (inner, outer)
            for name, (a, b), z0, z1 in (
                (f"tool_finger_{side}", link, self.palm_depth_m, pad_top),
                (f"tool_pad_{side}", pad, pad_top, self.tip_m),
            ):
                lo_x, hi_x = sorted((s * a, s * b))
                shapes.append(_box(name, (lo_x, -hw, z0), (hi_x, hw, z1)))
        return tuple(shapes)

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "kind": self.kind,
            "length_m": self.length_m,
            "stroke_m": self.stroke_m,
            "grip_force_n": self.grip_force_n,
            "payload_kg": self.payload_kg,
            "pad_width_m": self.pad_width_m,
            "pad_length_m": self.pad_length_m,
            "finger_thickness_m": self.finger_thickness_m,
            "palm_m": list(self.palm_m),
            "palm_depth_m": self.palm_depth_m,
            "open_margin_m": self.open_margin_m,
        }


# Robotiq 2F-85: 85 mm stroke, 20–235 N grip force, 5 kg payload, fingertips
# 163 mm from the coupling's flange face (fingers closed), 22 mm wide pads.
ROBOTIQ_2F85 = ParallelJawTool(
    name="2f85",
    label="2F-85",
    stroke_m=0.085,
    grip_force_n=235.0,
    payload_kg=5.0,
    length_m=0.145,
    pad_width_m=0.022,
    pad_length_m=0.036,
    finger_thickness_m=0.012,
    palm_m=(0.090, 0.060),
    palm_depth_m=0.100,
    opening_m=0.085,
)

# Robotiq 2F-140: 140 mm stroke, 10–125 N grip force, 2.5 kg payload, longer
# finger linkage (fingertips 232 mm from the flange face), 27 mm wide pads.
ROBOTIQ_2F140 = ParallelJawTool(
    name="2f140",
    label="2F-140",
    stroke_m=0.140,
    grip_force_n=125.0,
    payload_kg=2.5,
    length_m=0.213,
    pad_width_m=0.027,
    pad_length_m=0.038,
    finger_thickness_m=0.012,
    palm_m=(0.110, 0.060),
    palm_depth_m=0.110,
    opening_m=0.140,
)
