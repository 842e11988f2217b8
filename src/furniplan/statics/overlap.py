"""Overlap joints: the patches of two parts that interpenetrate in the model.

An overlap deeper than ``Tolerances.overlap_m`` is a dowel in its hole, a tenon in its
mortise, or a modelling error; the hole itself is not in the model. It is read as a joint:
the inserted region is held by the host's walls on both sides, so it resists moving either
way along the overlap's least-width direction (the contact's normal, the direction a tenon
is tightest in). Its cross-section, the region's shadow along that normal, is where that
resistance acts, so the joint also resists turning across it, as a tenon does.

No friction is counted in the joint. With walls on both sides the statics could squeeze them
against each other to make any friction it liked, which a joint with clearance does not
have. The other directions (a dowel's other radial direction, a tenon sliding out along its
length) are left to the pair's other contacts and to friction elsewhere: conservative.
"""

from __future__ import annotations

import numpy as np

from furniplan.geometry.contacts import Contact
from furniplan.geometry.intersection import intersection_solid
from furniplan.geometry.part import Part
from furniplan.statics.patch import Patch
from furniplan.statics.polygons import hull_in_plane


def overlap_patches(pa: Part, pb: Part, contact: Contact) -> tuple[Patch, ...]:
    """One bilateral, frictionless patch per piece of the solid the two parts share.

    Each piece's cross-section lies across ``contact.normal`` through the piece's centroid;
    its area is the piece's volume over its depth along the normal. A solid the boolean
    cannot give (none when it fails) leaves the pair without a patch: it holds nothing.
    """
    solid, _ = intersection_solid(pa, pb)
    n = contact.normal
    out = []
    with np.errstate(invalid="ignore", divide="ignore"):  # slivers have no centroid
        pieces = solid.split(only_watertight=False) if len(solid.faces) else []
        for piece in pieces:
            volume = abs(float(piece.volume))
            vertices = np.asarray(piece.vertices)
            depth = float(np.ptp(vertices @ n))
            if volume <= 0.0 or depth <= 0.0 or len(vertices) < 4:
                continue
            centre = np.asarray(piece.center_mass, dtype=float)
            if not np.all(np.isfinite(centre)):
                centre = vertices.mean(axis=0)
            points = hull_in_plane(vertices, n, centre)
            out.append(Patch(pa.name, pb.name, points, n, volume / depth, centre, "overlap", False))
    return tuple(out)
