"""``check_stage``: whether a stage stays put.

Two tests, both needed:

1. contact forces exist that hold every free part in static equilibrium: normal forces
   pressing, never pulling, friction within the linearised cones, equal and opposite
   between free parts; one linear program (HiGHS, ``statics.system``). This is the classic
   test of an assembly's stability with friction (weak stability);
2. the friction those forces need is there without a squeeze nothing makes
   (``statics.squeeze``): rigid parts let the program press them together at will.

When the first test fails, the part named is the first of the three likeliest suspects of
``statics.blame`` that moves even with every other part held, else the likeliest; when the
second fails, the free part of the patch that slips.
"""

from __future__ import annotations

from furniplan.statics.blame import described, slip_verdict, suspects
from furniplan.statics.squeeze import worst_slip
from furniplan.statics.stage import Stage, StaticModel
from furniplan.statics.system import equilibrium_system, stands
from furniplan.statics.verdict import Verdict

_SUSPECTS = 3  # the likeliest suspects tried held-by-the-rest, each one small program


def check_stage(model: StaticModel, stage: Stage, friction: float) -> Verdict:
    """Whether ``stage`` of ``model`` stays put at friction coefficient ``friction`` (μ).

    Gravity acts along −z on every free part at its volume centroid. The stage's loads
    come and go (an arm pressing a part home), so it must stay put under gravity alone and
    with its loads. When it does not, the verdict names the part that cannot be held.
    """
    stage = stage.checked(model)
    if stage.loads:
        still = _verdict(model, Stage(stage.present, stage.fixed), friction)
        if not still.stays:
            return still
    return _verdict(model, stage, friction)


def _verdict(model: StaticModel, stage: Stage, friction: float) -> Verdict:
    """Both tests of the module docstring, under gravity and the stage's loads."""
    system = equilibrium_system(model, stage, friction)
    if not system.rows.free:
        return Verdict(True)
    if stands(system):
        slip = worst_slip(model, stage, friction)
        return Verdict(True) if slip is None else slip_verdict(model, stage, slip, friction)
    ranked = suspects(model, stage, system)
    if len(ranked) > 1:
        # The first that moves even with every other part held: the shelf with nothing
        # under it, not the side it drags along.
        moves = (n for n in ranked[:_SUSPECTS] if not _holds_alone(model, stage, n, friction))
        ranked = [next(moves, ranked[0])]
    return described(model, stage, system, ranked[0])


def _holds_alone(model: StaticModel, stage: Stage, name: str, friction: float) -> bool:
    """Whether part ``name`` of ``stage`` stays with every other part present held."""
    alone = Stage(stage.present, stage.present - {name}, stage.loads)
    system = equilibrium_system(model, alone, friction)
    return stands(system) and worst_slip(model, alone, friction) is None
