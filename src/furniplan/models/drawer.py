"""A drawer: a five-panel box behind a face panel that overhangs it left, right and on top.

The drawer box: bottom on the floor, left and right on the bottom, front and
back between them on the bottom. The face stands on the floor against the
box's front plane (-y), wider and taller than the box. Left is -x.
"""

from __future__ import annotations

from furniplan.models.panels import ModelParts, pair, panel
from furniplan.models.spec import ModelSpec, Options, require

PART_NAMES = ("bottom", "left", "right", "front", "back", "face")


def build(o: Options) -> ModelParts:
    w, d, h, t = (float(o[k]) for k in ("width", "depth", "height", "thickness"))
    ft, over = float(o["face_thickness"]), float(o["overhang"])
    require(min(w, h) >= 3 * t, "drawer", "'width', 'height', 'thickness'", "box too small")
    require(d - ft >= 3 * t, "drawer", "'depth', 'face_thickness', 'thickness'", "box too shallow")
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    yb = y0 + ft  # the box's front plane
    parts = {
        "bottom": panel((x0, yb, 0), (x1, y1, t)),
        "left": panel((x0, yb, t), (x0 + t, y1, h)),
        "right": panel((x1 - t, yb, t), (x1, y1, h)),
        "front": panel((x0 + t, yb, t), (x1 - t, yb + t, h)),
        "back": panel((x0 + t, y1 - t, t), (x1 - t, y1, h)),
        "face": panel((x0 - over, y0, 0), (x1 + over, yb, h + over)),
    }
    box = ("left", "right", "front", "back")
    contacts = {pair("bottom", p) for p in box}
    contacts |= {pair(a, b) for a in ("left", "right") for b in ("front", "back")}
    contacts |= {pair("face", p) for p in ("bottom", "left", "right", "front")}
    return ModelParts(parts, frozenset(contacts))


SPEC = ModelSpec(
    name="drawer",
    summary="drawer: five-panel box and a face panel overhanging it left, right and on top",
    options={
        "width": (float, 300.0, "drawer box size along x, mm"),
        "depth": (float, 300.0, "overall size along y, face included, mm"),
        "height": (float, 150.0, "drawer box height, mm"),
        "thickness": (float, 12.0, "thickness of the box panels, mm"),
        "face_thickness": (float, 18.0, "thickness of the face, mm"),
        "overhang": (float, 15.0, "how far the face passes the box left, right and on top, mm"),
    },
    ranges={
        "width": (100.0, 600.0),
        "depth": (100.0, 600.0),
        "height": (50.0, 400.0),
        "thickness": (6.0, 30.0),
        "face_thickness": (6.0, 40.0),
        "overhang": (0.0, 60.0),
    },
    build=build,
)
