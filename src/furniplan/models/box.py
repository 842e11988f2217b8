"""The paper's simple box (Fig. 5): six 18 mm panels.

Bottom on the floor, left and right standing on the bottom, front and back on
the bottom between left and right, top on the four sides. Front is -y, left -x.
"""

from __future__ import annotations

from furniplan.models.panels import ModelParts, pair, panel
from furniplan.models.spec import ModelSpec, Options, require

PART_NAMES = ("bottom", "left", "front", "back", "right", "top")


def build(o: Options) -> ModelParts:
    w, d, h, t = (float(o[k]) for k in ("width", "depth", "height", "thickness"))
    require(
        min(w, d, h) >= 3 * t,
        "box",
        "'width', 'depth', 'height', 'thickness'",
        f"every outer size must be at least 3 x thickness ({3 * t} mm)",
    )
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    parts = {
        "bottom": panel((x0, y0, 0), (x1, y1, t)),
        "left": panel((x0, y0, t), (x0 + t, y1, h - t)),
        "front": panel((x0 + t, y0, t), (x1 - t, y0 + t, h - t)),
        "back": panel((x0 + t, y1 - t, t), (x1 - t, y1, h - t)),
        "right": panel((x1 - t, y0, t), (x1, y1, h - t)),
        "top": panel((x0, y0, h - t), (x1, y1, h)),
    }
    sides = ("left", "front", "back", "right")
    contacts = {pair(cap, s) for cap in ("bottom", "top") for s in sides}
    contacts |= {pair(a, b) for a in ("left", "right") for b in ("front", "back")}
    return ModelParts(parts, frozenset(contacts))


SPEC = ModelSpec(
    name="box",
    summary="closed box of six panels (paper Fig. 5): bottom, left, front, back, right, top",
    options={
        "width": (float, 400.0, "outer size along x, mm"),
        "depth": (float, 300.0, "outer size along y, mm"),
        "height": (float, 300.0, "outer size along z, mm"),
        "thickness": (float, 18.0, "panel thickness, mm"),
    },
    ranges={
        "width": (100.0, 600.0),
        "depth": (100.0, 600.0),
        "height": (100.0, 600.0),
        "thickness": (6.0, 40.0),
    },
    build=build,
)
