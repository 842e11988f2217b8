"""``check_stage``: whether a stage stays put.

Two tests, both needed:

1. contact forces exist that hold every free part in static equilibrium: normal forces
   pressing, never pulling, friction within the linearised cones, equal and opposite
   between free parts; one linear program (HiGHS, ``statics.system``). This is the classic
   test of an assembly's stability with friction (weak stability). When it fails, a
   phase-one program names the part that moves (``statics.blame``);
2. the friction those forces need is there without a squeeze nothing makes
   (``statics.squeeze``): rigid parts let the program press them together at will.
"""

from __future__ import annotations

from furniplan.statics.blame import blame, slip_verdict
from furniplan.statics.squeeze import worst_slip
from furniplan.statics.stage import Stage, StaticModel
from furniplan.statics.system import equilibrium_system, stands
from furniplan.statics.verdict import Verdict


def check_stage(model: StaticModel, stage: Stage, friction: float) -> Verdict:
    """Whether ``stage`` of ``model`` stays put at friction coefficient ``friction`` (μ).

    Gravity acts along −z on every free part at its volume centroid, and the stage's loads
    where they are. When it does not stay, the verdict names the part that cannot be held.
    """
    system = equilibrium_system(model, stage.checked(model), friction)
    if not system.rows.free:
        return Verdict(True)
    if not stands(system):
        return blame(model, stage, system)
    slip = worst_slip(model, stage, friction)
    return Verdict(True) if slip is None else slip_verdict(model, slip, friction)
