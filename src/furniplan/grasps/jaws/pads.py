"""The jaws' pad-contact model, one for the planner and the simulator's pick check.

A pad is a rigid backing under a compliant layer. Closing on a part, it stops at
its first contact and presses in by up to ``PAD_COMPLIANCE_M``: its contact patch
is the pad's points within that of the first contact. A face off square to the
grasp axis by θ rises by ``patch · tan θ`` over a patch of that length, so it
bears on the pad over the patch the grasp needs (``MIN_OVERLAP_M``) when that
misfit is within the compliance: θ ≤ atan(compliance / patch), about 3.6° for the
minimum patch (``max_slant_deg``). Faces in the patch steeper than that (the
next facets of a round part, an edge's chamfer) touch the rubber but bear
nothing; the faces within it must give the contact.

A round part's mesh meets the pad where no facet is square to it, at the ridge
between two facets sloping away on either side (``ridge_points``): the round
surface the facets stand for is tangent to the pad along that line, and the
ridge can push back square to the pad, since the axis lies between its two faces'
normals. Squeezing turns a faceted part towards a facet square to the pads,
which grips it narrower by ``w (1 − cos θ)``; the ridge bears when the pads'
compliance takes that up, so a faceted rod's ridge bears and a square bar held
across its corners does not.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

# A modelling assumption for the pads' rubber: how far a pad's face gives under
# the grip force, over which it conforms to a face not quite square to it.
PAD_COMPLIANCE_M = 5e-4
MIN_OVERLAP_M = 0.008  # a fingertip grasp's pads cover the faces this far along the fingers
# Pad points across (TCP y) and along (TCP z) each pad, each a cell's centre, where
# the pads close: rows 1.5 mm apart put a row each side of a 12 mm rod's contact
# line under fingertips stopped 3.5 mm above the floor.
PAD_POINTS = (5, 24)


def pad_offsets(width_m: float, length_m: float) -> NDArray[np.float64]:
    """(k, 2) the ``PAD_POINTS`` of a pad ``width_m`` × ``length_m``, each a cell's
    centre, as (TCP y, TCP z), across then along: ``reshape(PAD_POINTS)`` gives
    the (across, along) grid."""
    ny, nz = PAD_POINTS
    gy = ((np.arange(ny) + 0.5) / ny - 0.5) * width_m
    gz = ((np.arange(nz) + 0.5) / nz - 0.5) * length_m
    YY, ZZ = np.meshgrid(gy, gz, indexing="ij")
    return np.stack([YY.ravel(), ZZ.ravel()], axis=1)


def max_slant_deg(patch_m: float = MIN_OVERLAP_M) -> float:
    """The largest angle (degrees) between the grasp axis and a face's normal at
    which the face still bears on a pad over a patch ``patch_m`` long."""
    return math.degrees(math.atan2(PAD_COMPLIANCE_M, patch_m))


def ridge_points(
    depth: NDArray[np.float64], facing: NDArray[np.float64], width_m: float
) -> NDArray[np.bool_]:
    """(ny, nz) the pad points of one pad that bear on a ridge (see module), from
    each point's first contact ``depth`` (ny, nz) outwards from the TCP plane
    (−inf where it touches nothing) and the cosine ``facing`` between the grasp
    axis and the face it meets there: in each column across the pad, the row
    that meets the part first (or the rows meeting it equally first, a ridge
    between them), within the compliance of the pad's first contact, with the
    rows either side, on the pad, meeting it farther off, where the turn to the
    facet under it (``width_m`` gripped) is within the two pads' compliance."""
    out = np.zeros(depth.shape, dtype=bool)
    top = depth.max()
    if not np.isfinite(top):
        return out
    turn_cos = 1.0 - 2.0 * PAD_COMPLIANCE_M / max(width_m, 1e-9)
    for j, col in enumerate(depth):
        first = np.flatnonzero(col >= col.max() - 1e-7)
        lo, hi = int(first[0]), int(first[-1])
        if hi - lo + 1 != len(first) or lo == 0 or hi == len(col) - 1:
            continue
        sides = col[[lo - 1, hi + 1]]
        if (
            col[lo] >= top - PAD_COMPLIANCE_M
            and np.isfinite(sides).all()
            and (facing[j, lo : hi + 1] >= turn_cos).all()
        ):
            out[j, lo : hi + 1] = True
    return out
