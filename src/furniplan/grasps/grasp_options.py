"""How grasps are sampled, for either tool (``GraspOptions``): the cup's spots on a
face (``CupSpots``), the jaws' sampling (``JawSampling``) and the holding model both
weigh a part by (``Friction``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CupSpots:
    """Where cup grasps are sampled: at most ``points_per_face`` points on each face,
    each at least a cup radius from the others, and ``spins`` turns about the face
    normal at each, evenly spaced from the face's longest edge."""

    points_per_face: int = 4
    spins: int = 4

    def __post_init__(self) -> None:
        if self.spins < 1:
            raise ValueError(f"spins must be at least 1, got {self.spins}")


@dataclass(frozen=True)
class Friction:
    """The holding model: pad friction coefficient, density (kg/m^3) used for the
    part's mass, and the push (N) the arm exerts when inserting the part."""

    mu: float = 0.5
    density_kg_m3: float = 700.0
    push_n: float = 20.0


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
