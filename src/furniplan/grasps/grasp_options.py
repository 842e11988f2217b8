"""How grasps are sampled, for either tool (``GraspOptions``)."""

from __future__ import annotations

from dataclasses import dataclass

from furniplan.grasps.grasps import CupSpots
from furniplan.grasps.jaw_friction import Friction


@dataclass(frozen=True)
class JawSampling:
    """How antipodal grasps are sampled: ``samples`` surface points cast, ``angles``
    approach directions per pair, two normals opposite within ``normal_cos`` (ASAP and
    Fabrica keep 0.95), ``max_pairs`` pairs per round (best lever first, spread over
    the part), and the fingers' least clearance from the other parts and the floor."""

    samples: int = 600
    angles: int = 12
    normal_cos: float = 0.95
    max_pairs: int = 40
    clearance_m: float = 0.002


@dataclass(frozen=True)
class GraspOptions:
    """How grasps are sampled: the seed that breaks ties, the cup's spots on each
    face, the jaws' holding model and sampling."""

    seed: int = 0
    spots: CupSpots = CupSpots()  # noqa: RUF009 - frozen, safe as a default
    friction: Friction = Friction()  # noqa: RUF009 - frozen, safe as a default
    jaws: JawSampling = JawSampling()  # noqa: RUF009 - frozen, safe as a default
