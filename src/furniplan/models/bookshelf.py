"""A bookshelf with internal shelves, in columns split by vertical dividers.

The paper's internal-shelf case: shelves sit between the sides (or dividers),
below the top, touching nothing above or below them. Layout: left and right
sides stand on the floor; the bottom lies on the floor between them; the top
lies on the sides; dividers stand on the bottom under the top; each column's
shelves are spaced evenly between the bottom and the top. With ``back = 1`` a
back panel stands on the floor behind everything, between the sides, under
the top. The front (-y) is open.

Part count: ``4 + (columns - 1) + shelves + back`` = ``3 + columns + shelves + back``.
``shelves`` is the total over all columns, spread as evenly as possible
(the leftmost columns take the remainder).
"""

from __future__ import annotations

import math

from furniplan.errors import ConfigError
from furniplan.models.panels import ModelParts, pair, panel
from furniplan.models.spec import ModelSpec, Options, require

MIN_CELL_MM = 40.0
MIN_GAP_MM = 20.0
MAX_SIZE_MM = 800.0


def shelves_per_column(shelves: int, columns: int) -> list[int]:
    """How many shelves each column (left to right) holds."""
    base, extra = divmod(shelves, columns)
    return [base + (1 if j < extra else 0) for j in range(columns)]


def part_count(columns: int, shelves: int, back: int = 0) -> int:
    """The number of parts the bookshelf with these options has."""
    return 3 + columns + shelves + back


def _shelf_name(column: int, row: int, columns: int, width: int) -> str:
    if columns == 1:
        return f"shelf_{row:0{width}d}"
    return f"shelf_{column:0{width}d}_{row:0{width}d}"


def build(o: Options) -> ModelParts:
    w, d, h, t = (float(o[k]) for k in ("width", "depth", "height", "thickness"))
    columns, shelves, back = int(o["columns"]), int(o["shelves"]), int(o["back"])
    cell = (w - (columns + 1) * t) / columns
    require(
        cell >= MIN_CELL_MM,
        "bookshelf",
        "'width', 'thickness', 'columns'",
        f"each column must be at least {MIN_CELL_MM} mm wide inside (it is {cell:.1f} mm)",
    )
    counts = shelves_per_column(shelves, columns)
    most = max(counts)
    gap = (h - 2 * t - most * t) / (most + 1)
    require(
        gap >= MIN_GAP_MM,
        "bookshelf",
        "'height', 'thickness', 'shelves', 'columns'",
        f"the space between shelves must be at least {MIN_GAP_MM} mm (it is {gap:.1f} mm)",
    )
    require(d >= 3 * t, "bookshelf", "'depth', 'thickness'", "depth must be >= 3 x thickness")
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    y_in = y1 - t if back else y1  # rear face of everything inside
    z_top = h - t
    # Left faces of the cells; a divider spans [cell_lo[j] + cell, cell_lo[j + 1]].
    cell_lo = [x0 + t + j * (cell + t) for j in range(columns)]
    cell_hi = [lo + cell for lo in cell_lo]
    cell_hi[-1] = x1 - t
    parts = {
        "left": panel((x0, y0, 0), (x0 + t, y1, z_top)),
        "right": panel((x1 - t, y0, 0), (x1, y1, z_top)),
        "bottom": panel((x0 + t, y0, 0), (x1 - t, y_in, t)),
        "top": panel((x0, y0, z_top), (x1, y1, h)),
    }
    contacts = {pair(s, c) for s in ("left", "right") for c in ("bottom", "top")}
    digits = len(str(max(columns - 1, 1)))
    dividers = [f"divider_{k:0{digits}d}" for k in range(1, columns)]
    for k, name in enumerate(dividers):
        parts[name] = panel((cell_hi[k], y0, t), (cell_lo[k + 1], y_in, z_top))
        contacts |= {pair(name, "bottom"), pair(name, "top")}
    bounds = ["left", *dividers, "right"]  # walls left and right of each column
    digits = len(str(max(columns, most)))
    for j, count in enumerate(counts):
        g = (h - 2 * t - count * t) / (count + 1)
        for i in range(1, count + 1):
            name = _shelf_name(j + 1, i, columns, digits)
            z = t + i * g + (i - 1) * t
            parts[name] = panel((cell_lo[j], y0, z), (cell_hi[j], y_in, z + t))
            contacts |= {pair(name, bounds[j]), pair(name, bounds[j + 1])}
    if back:  # every other part touches the back with its rear face
        contacts |= {pair("back", n) for n in parts}
        parts["back"] = panel((x0 + t, y_in, 0), (x1 - t, y1, z_top))
    return ModelParts(parts, frozenset(contacts))


def bookshelf_options_for_parts(n: int, back: int = 0) -> dict[str, int | float]:
    """Options of a bookshelf with exactly ``n`` parts (n >= 4 + back, up to about 200).

    Columns and shelves per column grow together (a roughly square grid of
    compartments): ``columns`` is the largest c with c + c*c <= n - 3 - back,
    ``shelves = n - 3 - back - columns``. Width and height grow from the
    defaults toward 800 mm (within the two arms' reach) as compartments are
    added. Raises ``ConfigError`` when no such bookshelf fits.
    """
    m = n - 3 - back
    if m < 1:
        raise ConfigError(f"a bookshelf has at least {4 + back} parts (back={back}); asked {n}")
    t = float(SPEC.options["thickness"][1])
    columns = max(1, int((math.isqrt(1 + 4 * m) - 1) // 2))
    columns = min(columns, int((MAX_SIZE_MM - t) // (MIN_CELL_MM + t)))
    shelves = m - columns
    rows = math.ceil(shelves / columns) + 1
    width = min(
        MAX_SIZE_MM, max(float(SPEC.options["width"][1]), columns * 150 + (columns + 1) * t)
    )
    height = min(MAX_SIZE_MM, max(float(SPEC.options["height"][1]), rows * 100 + (rows + 1) * t))
    options: dict[str, int | float] = {
        "columns": columns,
        "shelves": shelves,
        "back": back,
        "width": width,
        "height": height,
    }
    try:
        built = SPEC.build(SPEC.resolve(options))
    except ConfigError as error:
        raise ConfigError(f"no bookshelf with {n} parts fits: {error}") from None
    if len(built.parts) != n:
        raise RuntimeError(f"bookshelf options {options} give {len(built.parts)} parts, not {n}")
    return options


SPEC = ModelSpec(
    name="bookshelf",
    summary="bookshelf: sides, bottom, top, dividers between columns, internal shelves, "
    "optional back; 3 + columns + shelves + back parts",
    options={
        "width": (float, 400.0, "outer size along x, mm"),
        "depth": (float, 250.0, "outer size along y, mm"),
        "height": (float, 450.0, "outer size along z, mm"),
        "thickness": (float, 18.0, "panel thickness, mm"),
        "columns": (int, 1, "columns of shelves, separated by vertical dividers"),
        "shelves": (int, 2, "internal shelves in total, spread evenly over the columns"),
        "back": (int, 0, "1 adds a back panel behind the shelves, 0 leaves the back open"),
    },
    ranges={
        "width": (150.0, MAX_SIZE_MM),
        "depth": (100.0, 500.0),
        "height": (150.0, MAX_SIZE_MM),
        "thickness": (6.0, 40.0),
        "columns": (1, 20),
        "shelves": (0, 400),
        "back": (0, 1),
    },
    build=build,
)
