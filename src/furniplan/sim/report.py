"""``ValidationReport``: what the MuJoCo replay of a plan found."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Collision:
    """Two bodies interpenetrating beyond the tolerance over a time span.

    body_a, body_b: labels such as "arm A link 3", "part 'top'", "floor".
    step: index of the step the contact starts in (None outside every step).
    start_s, end_s: first and last sample time with the contact.
    depth_m: the deepest penetration seen; time_s: when; position: (3,) where
        (world, metres); shapes: the arms' shapes that met there, by the planner's
        names ("tool_cup", "wrist2_joint"), the one shared model of each arm and tool.
    """

    body_a: str
    body_b: str
    step: int | None
    start_s: float
    end_s: float
    depth_m: float
    time_s: float
    position: tuple[float, float, float]
    shapes: tuple[str, ...] = ()

    def __str__(self) -> str:
        where = "outside any step" if self.step is None else f"step {self.step}"
        by = f" ({', '.join(self.shapes)})" if self.shapes else ""
        return (
            f"{self.body_a} x {self.body_b}{by}: {self.depth_m * 1e3:.1f} mm deep at "
            f"t={self.time_s:.2f} s ({where}, {self.start_s:.2f}-{self.end_s:.2f} s)"
        )


@dataclass(frozen=True)
class PoseError:
    """A part's pose against where it should be.

    kind: "final" (after the last step, against its assembled pose) or "pick"
        (when suction starts, the tool against the grasp on the part).
    position_mm, rotation_deg: the error; ok: within the tolerances.
    """

    part: str
    kind: str
    position_mm: float
    rotation_deg: float
    ok: bool
    time_s: float = 0.0

    def __str__(self) -> str:
        return (
            f"{self.kind} pose of part {self.part!r}: {self.position_mm:.2f} mm, "
            f"{self.rotation_deg:.3f} deg{'' if self.ok else ' (too far)'}"
        )


@dataclass(frozen=True)
class LimitViolation:
    """A joint outside its range or moving too fast.

    kind: "position" (rad), "speed" (rad/s) or "jump" (rad: a segment starts
        away from where the arm is); joint: 1..6; value vs limit.
    """

    arm: str
    joint: int
    kind: str
    time_s: float
    step: int | None
    value: float
    limit: float

    def __str__(self) -> str:
        unit = "rad/s" if self.kind == "speed" else "rad"
        return (
            f"arm {self.arm} joint {self.joint} {self.kind} {self.value:.3f} {unit} "
            f"beyond {self.limit:.3f} at t={self.time_s:.2f} s (step {self.step})"
        )


@dataclass(frozen=True)
class Drift:
    """A part that moved under gravity in the window after a step.

    moved_mm, rotated_deg: its largest displacement over the window.
    """

    step: int
    part: str
    moved_mm: float
    rotated_deg: float

    def __str__(self) -> str:
        return (
            f"after step {self.step}: part {self.part!r} moved {self.moved_mm:.1f} mm, "
            f"turned {self.rotated_deg:.1f} deg"
        )


@dataclass(frozen=True)
class ValidationReport:
    """The outcome of ``validate_plan``.

    ok: no collision, no limit violation, every pose within tolerance and (when
        the physics check ran) nothing moved under gravity, nor under a push the plan
        leaves to statics.
    collisions, pose_errors (final and pick poses), limit_violations, unstable:
        the findings; unsteady: the steps the plan says stay put unfastened (unheld, or
        held with no fastening note) whose parts move under the insertion push;
        staged_falls: the staged parts that fall tilted 2° for the time they wait
        (``staged_check.py``); errors: what makes the plan unreadable or incomplete (a
        part never placed, overlapping segments); notes: remarks that do not
        fail the plan (non-convex parts, ...).
    replay_time_s: wall time of the kinematic replay; physics_time_s of the
        gravity check (0 when not run); samples: replay instants checked.
    """

    ok: bool
    collisions: tuple[Collision, ...]
    pose_errors: tuple[PoseError, ...]
    limit_violations: tuple[LimitViolation, ...]
    notes: tuple[str, ...]
    replay_time_s: float
    unstable: tuple[Drift, ...] = ()
    physics_time_s: float = 0.0
    samples: int = 0
    errors: tuple[str, ...] = ()
    unsteady: tuple[str, ...] = ()
    staged_falls: tuple[str, ...] = ()

    def summary(self) -> str:
        """A few lines for a terminal."""
        bad_poses = [p for p in self.pose_errors if not p.ok]
        lines = [
            f"MuJoCo validation: {'OK' if self.ok else 'FAILED'} "
            f"({self.samples} samples, replay {self.replay_time_s:.2f} s"
            + (f", physics {self.physics_time_s:.2f} s)" if self.physics_time_s else ")"),
            f"  collisions: {len(self.collisions)}, pose errors: {len(bad_poses)}, "
            f"limit violations: {len(self.limit_violations)}, unstable: {len(self.unstable)}",
        ]
        lines.extend(f"  - error: {e}" for e in self.errors)
        lines.extend(f"  - not steady: {u}" for u in self.unsteady)
        lines.extend(f"  - staged part falls: {f}" for f in self.staged_falls)
        for item in (*self.collisions, *bad_poses, *self.limit_violations, *self.unstable):
            lines.append(f"  - {item}")
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)
