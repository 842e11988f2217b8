"""The checker's own arm model: a UR5, UR5e or UR10e as its DH chain (cross-checked against
``ur_analytic_ik``'s flange pose at every use), its joint limits and speeds, and
its shapes for collision checks: a coal capsule per link stretch, the suction tool's
tube and cup cylinders flat at their ends, or parallel jaws as the boxes the plan records.

Slimmer than the planner's, so a touch of the planner's margin is not reported;
none of it comes from ``furniplan.robot``.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import ur_analytic_ik
from numpy.typing import NDArray

from furniplan.check.replay import box_shape, capsule_shape

# UR5, UR5e and UR10e DH parameters, joint limits and speeds (Universal Robots' published
# table), the checker's own copy.
_DH = {
    "ur5": ((0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823), (0.0, -0.425, -0.39225, 0, 0, 0)),
    "ur5e": ((0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996), (0.0, -0.425, -0.3922, 0, 0, 0)),
    "ur10e": (
        (0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655),
        (0.0, -0.6127, -0.57155, 0, 0, 0),
    ),
}
KNOWN_MODELS = tuple(_DH)
# Per model, the link stretches' offsets along the joint axes (upper arm, forearm), the
# radii of the upper arm, forearm and wrist capsules, and where the wrist 1 capsule
# starts along its axis from DH frame 3's origin: inside the arm's real tubes and
# housings (from UR's drawings; the UR10e's wrist 1 housing ends 21 mm outside that
# origin, as MuJoCo Menagerie's model has it, so its capsule starts further in than
# the UR5's), so a miss here is a miss of the arm.
_LINKS = {
    "ur5": (0.136, 0.016, 0.045, 0.038, 0.038, 0.012),
    "ur5e": (0.138, 0.007, 0.045, 0.038, 0.038, 0.012),
    "ur10e": (0.176, 0.039, 0.055, 0.046, 0.040, 0.032),
}
_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
SPEED_RAD_S = np.full(6, np.pi)
LIMIT_RAD = np.array([2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi])
HOME_Q = np.array([0.0, -np.pi / 2, np.pi / 4, -np.pi / 4, -np.pi / 2, 0.0])


def _fk(q: NDArray[np.float64], d: tuple, a: tuple) -> NDArray[np.float64]:
    """(7, 4, 4) DH frames 0..6 in the base frame."""
    out = np.empty((7, 4, 4))
    out[0] = np.eye(4)
    for k in range(6):
        c, s = np.cos(q[k]), np.sin(q[k])
        ca, sa = np.cos(_ALPHA[k]), np.sin(_ALPHA[k])
        A = np.array(
            [
                [c, -s * ca, s * sa, a[k] * c],
                [s, c * ca, -c * sa, a[k] * s],
                [0.0, sa, ca, d[k]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        out[k + 1] = out[k] @ A
    return out


@dataclass(frozen=True)
class Jaws:
    """A parallel gripper as the plan records it (metres, flange frame)."""

    stroke: float
    pad_w: float
    pad_len: float
    finger_t: float
    palm: tuple[float, float]
    palm_depth: float
    margin: float

    @staticmethod
    def of(d: dict) -> Jaws | None:
        if d.get("kind") != "parallel":
            return None
        return Jaws(float(d["stroke_m"]), float(d["pad_width_m"]), float(d["pad_length_m"]),
                     float(d["finger_thickness_m"]), tuple(d["palm_m"]), float(d["palm_depth_m"]),
                     float(d.get("open_margin_m", 0.005)))  # fmt: skip

    def boxes(self, length: float, width: float) -> list[tuple[str, NDArray, NDArray]]:
        """(name, centre, half extents) in the flange frame, pads ``width`` apart.
        The finger links stand 3 mm back from the pads' faces."""
        px, py = 0.5 * self.palm[0], 0.5 * self.palm[1]
        out = [
            (
                "palm",
                np.array([0, 0, 0.5 * self.palm_depth]),
                np.array([px, py, 0.5 * self.palm_depth]),
            )
        ]
        tip, top = length + 0.5 * self.pad_len, length - 0.5 * self.pad_len
        for side, s in (("l", -1.0), ("r", 1.0)):
            for nm, inner, z0, z1 in (("finger", 0.5 * width + 0.003, self.palm_depth, top),
                                      ("pad", 0.5 * width, top, tip)):  # fmt: skip
                outer = 0.5 * width + self.finger_t
                c = np.array([s * 0.5 * (inner + outer), 0.0, 0.5 * (z0 + z1)])
                out.append((f"{nm}_{side}", c, np.array([0.5 * (outer - inner), 0.5 * self.pad_w,
                                                           0.5 * (z1 - z0)])))  # fmt: skip
        return out


@dataclass(frozen=True)
class Arm:
    """An arm for the checker: base pose, tool length and capsules (and jaws)."""

    name: str
    T_world_base: NDArray[np.float64]
    tool_length_m: float
    cup_radius_m: float
    model: str = "ur5"
    jaws: Jaws | None = None

    def frames(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        d, a = _DH[self.model]
        F = _fk(q, d, a)
        ref = np.asarray(getattr(ur_analytic_ik, self.model).forward_kinematics(*q), dtype=float)
        if np.abs(ref - F[6]).max() > 1e-6:
            raise AssertionError("checker FK disagrees with ur_analytic_ik")
        return self.T_world_base @ F

    def frames_many(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, 7, 4, 4) world DH frames 0..6 at configurations q (n, 6), each flange pose
        checked against ``ur_analytic_ik``."""
        d, a = _DH[self.model]
        F = np.tile(np.eye(4), (len(q), 7, 1, 1))
        for k in range(6):
            c, s = np.cos(q[:, k]), np.sin(q[:, k])
            ca, sa = np.cos(_ALPHA[k]), np.sin(_ALPHA[k])
            A = np.zeros((len(q), 4, 4))
            A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = c, -s * ca, s * sa, a[k] * c
            A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = s, c * ca, -c * sa, a[k] * s
            A[:, 2, 1], A[:, 2, 2], A[:, 2, 3], A[:, 3, 3] = sa, ca, d[k], 1.0
            F[:, k + 1] = F[:, k] @ A
        fk = getattr(ur_analytic_ik, self.model).forward_kinematics
        ref = np.array([fk(*qi) for qi in q]).reshape(-1, 4, 4)
        if len(q) and np.abs(ref - F[:, 6]).max() > 1e-6:
            raise AssertionError("checker FK disagrees with ur_analytic_ik")
        return self.T_world_base @ F

    @property
    def T_flange_tcp(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[2, 3] = self.tool_length_m
        return T

    def shapes(self, F: NDArray[np.float64], width: NDArray[np.float64], margin_m: float):
        """The arm's shapes over frames F (n, 7, 4, 4): a capsule per link stretch, then
        the cup, or the jaws' boxes with their pads ``width`` (n,) apart."""
        o, z = F[:, :, :3, 3], F[:, :, :3, 2]
        up, fore, r_up, r_fore, r_wr, wrist_start = _LINKS[self.model]
        stretches = [
            ("upper_arm", o[:, 1] + up * z[:, 1], o[:, 2] + up * z[:, 2], r_up),
            ("forearm", o[:, 2] + fore * z[:, 2], o[:, 3] + fore * z[:, 3], r_fore),
            # Along the wrist 1 and wrist 2 axes, inside the planner's housings (a
            # single o3 -> o5 capsule would cut across the corner, outside them).
            ("wrist", o[:, 3] + wrist_start * z[:, 3], o[:, 4], r_wr),
            ("wrist2", o[:, 4], o[:, 5], r_wr),
        ]
        if self.jaws is None:
            cup_top = o[:, 6] + (self.tool_length_m - 0.02) * z[:, 6]
            tcp = o[:, 6] + self.tool_length_m * z[:, 6]
            stretches += [
                ("tool", o[:, 6], cup_top, 0.016),
                ("cup", cup_top, tcp, self.cup_radius_m),
            ]
        # The tool's tube ends flat where the cup begins: a capsule's round end would reach
        # past it, over a cup narrower than the tube, where the planner's tool has none.
        out = [capsule_shape(nm, p0, p1, r, margin_m, flat=nm in ("cup", "tool"))
               for nm, p0, p1, r in stretches]  # fmt: skip
        if self.jaws is None:
            return out
        boxes = self.jaws.boxes(self.tool_length_m, 0.0)
        centre = np.zeros((len(boxes), len(width), 3))
        for w in np.unique(width):
            at = width == w
            for k, (_, c, _) in enumerate(self.jaws.boxes(self.tool_length_m, float(w))):
                centre[k, at] = c
        return out + [box_shape(nm, h, F[:, 6], centre[k], margin_m)
                      for k, (nm, _, h) in enumerate(boxes)]  # fmt: skip

    def tool_boxes(
        self, q: NDArray[np.float64], width: float
    ) -> list[tuple[str, coal.Box, coal.Transform3s]]:
        """The jaws' boxes in the world, pads ``width`` apart (none for a cup)."""
        if self.jaws is None:
            return []
        F = self.frames(q)[6]
        out = []
        for nm, c, h in self.jaws.boxes(self.tool_length_m, width):
            out.append(
                (
                    nm,
                    coal.Box(*(2 * h)),
                    coal.Transform3s(F[:3, :3].copy(), F[:3, :3] @ c + F[:3, 3]),
                )
            )
        return out

    def tcp(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        F = self.frames(q)[6]
        T = np.eye(4)
        T[2, 3] = self.tool_length_m
        return F @ T
