"""Settings for a planning run: the one ``Tolerances`` value and ``PlanConfig``.

All lengths are metres, all angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, get_args

Strategy = Literal["default", "paper"]
"""The sequence search: "default", ours (a memoised search over blocking sets, straight
lines, slides, SE(3) RRT-Connect); "paper", the paper's IDDFS with translation-only
RRT-Connect."""
ContactRule = Literal["connected", "paper"]
"""Which stages of the assembly may stand: "connected", the parts left form one piece;
"paper", every part left touches another (``sequence/rules.py``)."""
Orientation = Literal["as-is", "auto"]
"""How the assembly may rest: "as-is", as modelled; "auto", the planner may turn it
onto another resting face."""
TOOL_LENGTH_M = 0.12
"""The vacuum tool's length, flange to cup face (the paper's; ``VacuumTool``), also of
a plan that records no tool."""
CUP_DIAMETER_M = 0.03
"""The vacuum cup's diameter (``--cup``), 30 mm so that it fits on table legs and trims."""
STRATEGIES: tuple[Strategy, ...] = get_args(Strategy)
CONTACT_RULES: tuple[ContactRule, ...] = get_args(ContactRule)
ORIENTATIONS: tuple[Orientation, ...] = get_args(Orientation)

Validity = Literal["fast", "exact"]
"""How arm configurations are checked: "fast", batched conservative bounds with the
exact test where they cannot decide; "exact", the coal test of every pair on the real
shapes (the oracle of the property tests and the baseline of the benchmarks). Both
give the same verdicts."""


@dataclass(frozen=True)
class Tolerances:
    """Every tolerance furniplan uses; code and tests read them from here.

    contact_m:
        Two parts closer than this touch (paper: "in contact").
    contact_relative:
        Contact tolerance also scales with the smaller part: a pair touches if
        their gap is below ``max(contact_m, contact_relative * thinnest)``.
        Real CAD exports have small gaps between parts meant to touch.
    overlap_m:
        Interpenetration below this in the model is ignored; above it is
        reported as an overlap already present in the model (dowels, tenons,
        modelling error) and allowed, but never deepened, during motion.
    collision_m:
        A moving part may sink this far into another before it counts as a
        collision. Touching is never a collision.
    motion_step_fraction:
        Along a motion, checks are at most this fraction of the thinnest part
        apart (docs/architecture.md: never coarser than half the thinnest part).
    arm_motion_step_m:
        Along an arm motion no point of the arm moves more than this between
        two collision checks.
    ik_position_m, ik_rotation_rad:
        Largest pose error accepted from inverse kinematics.
    placement_m:
        A part is in place while no point of it is farther than this from where it
        should be; a partial assembly stays put while every part stays within it.
        2 mm: the clearance a dowel or a groove of flat-pack furniture gives, so a part
        this close still goes home; and far above the sinking of a simulator's soft
        contacts under a part's weight (tenths of a millimetre).
    open_hole_m:
        A hole in a part's mesh at most this wide is closed at load by a fan of
        triangles (``geometry/open_mesh.py``).
    open_shell_m:
        A part whose mesh stays open collides as a shell: its surface and the
        surface this far inwards, joined along the holes.
    staged_tip_rad:
        A part waiting on the floor must be tilted at least this far before it
        falls (``staging/resting.py``): 10°, so the floor's vibration or an arm
        brushing past does not knock it over. A grasp that can pick the part only
        from a pose tipping sooner is refused: the part needs a fixture or a rack.
    """

    contact_m: float = 1.0e-3
    contact_relative: float = 0.05
    overlap_m: float = 2.0e-4
    collision_m: float = 1.0e-4
    motion_step_fraction: float = 0.5
    arm_motion_step_m: float = 5.0e-3
    ik_position_m: float = 1.0e-5
    ik_rotation_rad: float = 1.0e-4
    placement_m: float = 2.0e-3
    open_hole_m: float = 0.03
    open_shell_m: float = 0.004
    staged_tip_rad: float = math.radians(10.0)


@dataclass(frozen=True)
class PlanConfig:
    """Options of one planning run. ``seed`` makes every random choice repeatable."""

    tolerances: Tolerances = field(default_factory=Tolerances)
    strategy: Strategy = "default"
    contact_rule: ContactRule = "connected"
    orientation: Orientation = "auto"
    seed: int = 0
    timeout_s: float = 300.0
    # The suction cup of the default workcell's tool (``--cup``), metres.
    cup_diameter_m: float = CUP_DIAMETER_M
    rrt_time_s: float = 2.0
    validity: Validity = "fast"
    # How joint paths are timed: "toppra", time-optimal along a spline through the
    # waypoints once its samples are certified free; "corners", stopping at each one.
    timing: Literal["toppra", "corners"] = "toppra"
    # The tool on each arm (``--tool``), as (arm, spec): "suction" (a cup of
    # ``cup_diameter_m``), "suction:20" (a 20 mm cup), "2f85" or "2f140"; None (``--tool
    # auto``): the planner picks each arm's tool from the offer (``tool_choice.py``).
    tools: tuple[tuple[str, str], ...] | None = None
    # Parallel jaws: friction coefficient between pads and part, the part's
    # density when only its volume is known (kg/m^3, particle board), and the
    # push the arm exerts inserting a part (N).
    friction: float = 0.5
    density_kg_m3: float = 700.0
    insert_push_n: float = 20.0
    # The vacuum of the suction cups (kPa below ambient, ``--vacuum``): when given, a
    # cup carries a part only where vacuum times its area holds the load
    # (``grasps/suction/hold.py``); None: a cup holds whatever it carries.
    vacuum_kpa: float | None = None

    def with_tools(self, tools: dict[str, str]) -> PlanConfig:
        """These options with the tools fixed: arm → spec."""
        return replace(self, tools=tuple(sorted(tools.items())))
