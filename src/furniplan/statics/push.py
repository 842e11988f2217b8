"""The insertion push: the loads one step puts on the parts already in place.

The part being inserted is at its final pose, held by its own arm (its weight is on the arm,
not on the assembly), and pressed along the last direction of its finishing path with the
arm's push. The push reaches the assembly through the patches between the inserted part and
the parts present that face it: a face takes a share in proportion to its area times how
squarely it faces the push, ``max(0, −n·d)`` with n its normal out of the present part
towards the inserted one (a joint of the model, which resists both ways, ``|n·d|``). That
is the share a uniform pressure along d over the inserted part's contact faces would give.
Each share pushes along d at its patch's centroid. Edge contacts have no area: when they
are all that face the push, they share it equally. When nothing faces the push (the part
slides in alongside the others) the arm takes it and no push reaches the assembly.

The inserted part is no support of the stage's other parts here: it only pushes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import ConfigError
from furniplan.statics.stage import Load, StaticModel


def insertion_push(
    model: StaticModel,
    inserted: str,
    present: frozenset[str],
    direction: NDArray[np.float64],
    push_n: float,
) -> tuple[Load, ...]:
    """The loads on ``present`` of inserting ``inserted`` with ``push_n`` newtons along
    ``direction`` (3,), a unit vector into the assembly (the finishing path's last
    direction). Empty when no patch between them faces the push."""
    model.assembly.part(inserted)  # the error lists the valid names
    if inserted in present:
        raise ConfigError(f"the part being inserted, {inserted!r}, is not yet present")
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    shares, points, parts = [], [], []
    for patch in model.patches:
        other = patch.b if patch.a == inserted else patch.a if patch.b == inserted else None
        if other is None or other not in present:
            continue
        facing = float(-patch.normal_out_of(other) @ d)
        facing = abs(facing) if patch.bilateral else max(0.0, facing)
        if facing > 1e-9:
            shares.append((facing, patch.area_m2))
            points.append(patch.centroid)
            parts.append(other)
    if not shares:
        return ()
    facing, area = np.array(shares).T
    weight = facing * area if area.sum() > 0.0 else facing
    weight = weight / weight.sum()
    return tuple(
        Load(part, push_n * w * d, point)
        for part, w, point in zip(parts, weight, points, strict=True)
        if w > 0.0
    )
