"""A cabinet carcass whose back panel sits in grooves: the paper's "slid sideways into place".

Bottom on the floor, left and right standing on the bottom, top on the sides.
A groove runs the full height of each side's inner face, and stopped grooves
of the same section run along the bottom's upper face and the top's lower
face; the back panel fills the grooves exactly. Captured on four edges, the
back cannot leave straight out the back (+y) or front: only by sliding up
along the side grooves once the top is gone. Front is -y, left -x.
"""

from __future__ import annotations

from furniplan.models.panels import ModelParts, cut, pair, panel
from furniplan.models.spec import ModelSpec, Options, require

PART_NAMES = ("bottom", "left", "right", "back", "top")
_OVERCUT_MM = 1.0  # cutters pass beyond the faces they open, so no coplanar boolean faces


def build(o: Options) -> ModelParts:
    w, d, h, t = (float(o[k]) for k in ("width", "depth", "height", "thickness"))
    bt, gd, inset = float(o["back_thickness"]), float(o["groove_depth"]), float(o["back_inset"])
    require(gd <= t - 6, "cabinet", "'groove_depth', 'thickness'", "grooves must leave 6 mm")
    require(bt <= t, "cabinet", "'back_thickness', 'thickness'", "back must not exceed thickness")
    require(
        inset + bt <= d / 2,
        "cabinet",
        "'back_inset', 'back_thickness', 'depth'",
        "the back must lie in the rear half of the cabinet",
    )
    require(min(w, h) >= 3 * t, "cabinet", "'width', 'height', 'thickness'", "too small")
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    g1 = y1 - inset
    g0 = g1 - bt
    bx0, bx1 = x0 + t - gd, x1 - t + gd  # the back's x extent, into both side grooves
    bz0, bz1 = t - gd, h - t + gd  # the back's z extent, into bottom and top grooves
    e = _OVERCUT_MM
    parts = {
        "bottom": cut(panel((x0, y0, 0), (x1, y1, t)), [panel((bx0, g0, bz0), (bx1, g1, t + e))]),
        "left": cut(
            panel((x0, y0, t), (x0 + t, y1, h - t)),
            [panel((bx0, g0, t - e), (x0 + t + e, g1, h - t + e))],
        ),
        "right": cut(
            panel((x1 - t, y0, t), (x1, y1, h - t)),
            [panel((x1 - t - e, g0, t - e), (bx1, g1, h - t + e))],
        ),
        "back": panel((bx0, g0, bz0), (bx1, g1, bz1)),
        "top": cut(
            panel((x0, y0, h - t), (x1, y1, h)), [panel((bx0, g0, h - t - e), (bx1, g1, bz1))]
        ),
    }
    contacts = {pair(c, s) for c in ("bottom", "top") for s in ("left", "right")}
    contacts |= {pair("back", p) for p in ("bottom", "left", "right", "top")}
    return ModelParts(parts, frozenset(contacts))


SPEC = ModelSpec(
    name="cabinet",
    summary="cabinet carcass with a back panel captured in grooves (slides out only along them)",
    options={
        "width": (float, 400.0, "outer size along x, mm"),
        "depth": (float, 300.0, "outer size along y, mm"),
        "height": (float, 400.0, "outer size along z, mm"),
        "thickness": (float, 18.0, "thickness of sides, top and bottom, mm"),
        "back_thickness": (float, 6.0, "thickness of the back panel (= groove width), mm"),
        "groove_depth": (float, 8.0, "depth of the grooves, mm"),
        "back_inset": (float, 12.0, "distance from the rear edges to the grooves, mm"),
    },
    ranges={
        "width": (150.0, 600.0),
        "depth": (100.0, 600.0),
        "height": (150.0, 600.0),
        "thickness": (12.0, 40.0),
        "back_thickness": (3.0, 20.0),
        "groove_depth": (3.0, 20.0),
        "back_inset": (4.0, 100.0),
    },
    build=build,
)
