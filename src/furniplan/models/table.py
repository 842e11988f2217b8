"""The paper's table (Fig. 6): a top on four legs, four trims (aprons) under the top.

Legs stand on the floor at the corners, flush with the top's edges; the top
lies on the legs; each trim sits between two legs, flush with their outer
faces, touching the top above. Front is -y, left -x.
"""

from __future__ import annotations

from furniplan.models.panels import ModelParts, pair, panel
from furniplan.models.spec import ModelSpec, Options, require

LEGS = ("leg_front_left", "leg_front_right", "leg_back_left", "leg_back_right")
TRIMS = ("trim_front", "trim_back", "trim_left", "trim_right")
PART_NAMES = ("top", *LEGS, *TRIMS)


def build(o: Options) -> ModelParts:
    w, d, h = float(o["width"]), float(o["depth"]), float(o["height"])
    tt, leg = float(o["top_thickness"]), float(o["leg"])
    th, ta = float(o["trim_height"]), float(o["trim_thickness"])
    require(
        ta + 5 <= leg, "table", "'trim_thickness', 'leg'", "trims must be 5 mm thinner than legs"
    )
    require(
        min(w, d) - 2 * leg >= 50,
        "table",
        "'width', 'depth', 'leg'",
        "the legs must leave at least 50 mm between them on each side",
    )
    require(
        h - tt - th >= 50,
        "table",
        "'height', 'top_thickness', 'trim_height'",
        "the trims must end at least 50 mm above the floor",
    )
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    zl = h - tt  # underside of the top = top of legs and trims
    zt = zl - th
    parts = {
        "top": panel((x0, y0, zl), (x1, y1, h)),
        "leg_front_left": panel((x0, y0, 0), (x0 + leg, y0 + leg, zl)),
        "leg_front_right": panel((x1 - leg, y0, 0), (x1, y0 + leg, zl)),
        "leg_back_left": panel((x0, y1 - leg, 0), (x0 + leg, y1, zl)),
        "leg_back_right": panel((x1 - leg, y1 - leg, 0), (x1, y1, zl)),
        "trim_front": panel((x0 + leg, y0, zt), (x1 - leg, y0 + ta, zl)),
        "trim_back": panel((x0 + leg, y1 - ta, zt), (x1 - leg, y1, zl)),
        "trim_left": panel((x0, y0 + leg, zt), (x0 + ta, y1 - leg, zl)),
        "trim_right": panel((x1 - ta, y0 + leg, zt), (x1, y1 - leg, zl)),
    }
    between = {
        "trim_front": ("leg_front_left", "leg_front_right"),
        "trim_back": ("leg_back_left", "leg_back_right"),
        "trim_left": ("leg_front_left", "leg_back_left"),
        "trim_right": ("leg_front_right", "leg_back_right"),
    }
    contacts = {pair("top", p) for p in (*LEGS, *TRIMS)}
    contacts |= {pair(trim, leg_name) for trim, legs in between.items() for leg_name in legs}
    return ModelParts(parts, frozenset(contacts))


SPEC = ModelSpec(
    name="table",
    summary="table (paper Fig. 6): top, four legs, four trims between the legs under the top",
    options={
        "width": (float, 450.0, "top size along x, mm"),
        "depth": (float, 350.0, "top size along y, mm"),
        "height": (float, 350.0, "overall height, mm"),
        "top_thickness": (float, 18.0, "thickness of the top, mm"),
        "leg": (float, 40.0, "side of the square legs, mm"),
        "trim_height": (float, 60.0, "height of the trims, mm"),
        "trim_thickness": (float, 18.0, "thickness of the trims, mm"),
    },
    ranges={
        "width": (200.0, 700.0),
        "depth": (200.0, 700.0),
        "height": (150.0, 700.0),
        "top_thickness": (6.0, 40.0),
        "leg": (15.0, 100.0),
        "trim_height": (10.0, 200.0),
        "trim_thickness": (6.0, 60.0),
    },
    build=build,
)
