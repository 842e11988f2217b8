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
"""

from __future__ import annotations

import math

# A modelling assumption for the pads' rubber: how far a pad's face gives under
# the grip force, over which it conforms to a face not quite square to it.
PAD_COMPLIANCE_M = 5e-4
MIN_OVERLAP_M = 0.008  # a fingertip grasp's pads cover the faces this far along the fingers


def max_slant_deg(patch_m: float = MIN_OVERLAP_M) -> float:
    """The largest angle (degrees) between the grasp axis and a face's normal at
    which the face still bears on a pad over a patch ``patch_m`` long."""
    return math.degrees(math.atan2(PAD_COMPLIANCE_M, patch_m))
