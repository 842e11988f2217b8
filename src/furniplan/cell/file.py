"""Reading a cell file: YAML or JSON, checked against ``cell.schema.json`` (types,
unknown keys), then field by field (models, poses, speed limits, tools, tool
changers, the surface); every error names the file and the field (``arms.B.base``)
and says what is wrong.

The cell's world is the planner's: z up, z = 0 the top of the work surface (the
floor, or the table's top), the assembly centred on x = y = 0 on it. A base is the
pose of the arm's mounting face (its DH base frame): ``base`` (x, y, z) and
``yaw_deg``, its turn about z (0: the arm stretches along -x at zero joint angles;
without it, the arm faces the work centre).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from furniplan.cell.arm_options import speed_limits, tool_changer
from furniplan.cell.mesh_obstacle import mesh_obstacle
from furniplan.errors import ConfigError
from furniplan.robot.arm import ArmModel, arm_model
from furniplan.robot.tool import Tool
from furniplan.robot.tool_specs import make_tool, tool_mass_kg
from furniplan.robot.workcell import (
    ArmMount,
    MeshObstacle,
    Obstacle,
    Surface,
    ToolChanger,
    Workcell,
    base_facing,
    pedestal_radius_m,
    yawed,
)

if TYPE_CHECKING:
    # Loaded where a cell file is read: a plan in the default cell reads none.
    from jsonschema.exceptions import ValidationError

_MAX_BYTES = 1 << 20
_LENGTH_TOL_M = 1e-3  # a pedestal meets what it stands on to a millimetre

Where = str
"""A field of the cell file, as its errors name it: ``arms.A.base[2]``."""


class CellFileError(ConfigError):
    """A cell file furniplan cannot use; the message names the file and the field."""


@cache
def cell_schema() -> dict[str, Any]:
    """The cell file's JSON Schema (``furniplan/data/cell.schema.json``)."""
    text = resources.files("furniplan").joinpath("data/cell.schema.json").read_text("utf-8")
    return dict(json.loads(text))


def read_cell_file(path: str | Path) -> dict[str, Any]:
    """The cell file's object, as read (YAML for ``.yaml``/``.yml``, else JSON)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > _MAX_BYTES:
            raise CellFileError(f"cell file {p}: {size} bytes; a cell file is at most 1 MiB")
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise CellFileError(f"cell file {p}: cannot read it ({err.strerror or err})") from None
    except UnicodeDecodeError:
        raise CellFileError(f"cell file {p}: not UTF-8 text") from None
    import yaml

    try:
        yaml_file = p.suffix.lower() in (".yaml", ".yml")
        data = yaml.safe_load(text) if yaml_file else json.loads(text)
    except (yaml.YAMLError, json.JSONDecodeError) as err:
        kind = "YAML" if p.suffix.lower() in (".yaml", ".yml") else "JSON"
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CellFileError(f"cell file {p}: not valid {kind}: {first}") from None
    if not isinstance(data, dict):
        raise CellFileError(f"cell file {p}: the file must hold one object (a mapping)")
    return data


def load_cell(path: str | Path) -> Workcell:
    """The cell of the file at ``path``. Raises ``CellFileError`` naming the field."""
    p = Path(path)
    data = read_cell_file(p)
    return cell_from_dict(data, source=f"cell file {p}", default_name=p.stem, folder=p.parent)


def cell_from_dict(
    data: Mapping[str, Any],
    source: str = "cell",
    default_name: str = "cell",
    folder: Path | None = None,
) -> Workcell:
    """The cell ``data`` describes (a cell file's object, or a plan's
    ``workcell.cell``). ``source`` starts every error message; ``folder``: where the
    mesh files it names are (the cell file's folder)."""
    return _Reader(source, folder).cell(data, default_name)


class _Reader:
    def __init__(self, source: str, folder: Path | None = None) -> None:
        self.source = source
        self.folder = folder

    def fail(self, where: Where, text: str) -> CellFileError:
        return CellFileError(f"{self.source}: {where}: {text}")

    # -- the whole cell ----------------------------------------------------------

    def cell(self, data: Mapping[str, Any], default_name: str) -> Workcell:
        self.check_schema(data)
        self.check_finite(data, "")
        surface = self.surface(data.get("surface", {"kind": "floor"}))
        arms = data["arms"]
        names = tuple(arms)
        built = {n: self.arm(n, arms[n], surface) for n in names}
        self.check_bases_apart(built)
        obstacles, meshes = self.obstacles(data.get("obstacles", []), built, surface)
        staging = tuple(self.region(k, r, surface) for k, r in enumerate(data.get("staging", [])))
        masses: dict[str, tuple[float, Where]] = {}
        for n in names:
            for spec, mass, where in built[n].tool_masses:
                known = masses.get(spec)
                if known is not None and abs(known[0] - mass) > 1e-12:
                    raise self.fail(where, f"tool {spec} weighs {known[0]} kg at {known[1]}")
                masses[spec] = (mass, where)
        first = built[names[0]]
        return Workcell(
            arm=first.model,
            mounts=tuple(ArmMount(n, built[n].T_world_base) for n in names),
            pedestal_radius_m=first.pedestal_radius_m,
            models=tuple((n, built[n].model) for n in names),
            pedestals=tuple((n, built[n].pedestal_radius_m) for n in names),
            obstacles=obstacles,
            meshes=meshes,
            payloads=tuple((n, p) for n in names if (p := built[n].payload_kg) is not None),
            offers=tuple((n, o) for n in names if (o := built[n].offer) is not None),
            tool_masses=tuple((spec, m) for spec, (m, _) in masses.items()),
            surface=surface,
            staging=staging,
            name=str(data.get("name", default_name)),
            changers=tuple((n, c) for n in names if (c := built[n].changer) is not None),
        )

    def check_schema(self, data: Mapping[str, Any]) -> None:
        from jsonschema import Draft202012Validator
        from jsonschema.exceptions import best_match

        validator = Draft202012Validator(cell_schema())
        error = best_match(validator.iter_errors(data))
        if error is None:
            return
        where = _where(error) or "the file"
        raise self.fail(where, _schema_text(error))

    def check_finite(self, value: object, where: Where) -> None:
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(where, f"{value} is not a number furniplan can use")
        if isinstance(value, Mapping):
            for k, v in value.items():
                self.check_finite(v, f"{where}.{k}" if where else str(k))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                self.check_finite(v, f"{where}[{i}]")

    # -- the parts of a cell -----------------------------------------------------

    def surface(self, d: Mapping[str, Any]) -> Surface:
        if d["kind"] == "floor":
            for key in ("height_m", "outline_m"):
                if key in d:
                    raise self.fail(f"surface.{key}", "only a table has it (kind: table)")
            return Surface()
        for key in ("height_m", "outline_m"):
            if key not in d:
                raise self.fail(f"surface.{key}", "a table needs its height_m and outline_m")
        height = float(d["height_m"])
        if height <= 0.0:
            raise self.fail("surface.height_m", f"{height} m: a table stands above the floor")
        x0, y0, x1, y1 = self.rectangle(d["outline_m"], "surface.outline_m")
        if not (x0 < 0.0 < x1 and y0 < 0.0 < y1):
            raise self.fail(
                "surface.outline_m", "the table must hold the work centre (x = y = 0), "
                "where the assembly stands"
            )  # fmt: skip
        return Surface(height, (x0, y0, x1, y1))

    def rectangle(
        self, corners: list[list[float]], where: Where
    ) -> tuple[float, float, float, float]:
        (x0, y0), (x1, y1) = corners
        if not (x0 < x1 and y0 < y1):
            raise self.fail(where, "give the corners [x_min, y_min], [x_max, y_max] (metres)")
        return float(x0), float(y0), float(x1), float(y1)

    def arm(self, name: str, d: Mapping[str, Any], surface: Surface) -> _Arm:
        at = f"arms.{name}"
        try:
            model = arm_model(str(d["model"]))
        except ConfigError as err:
            raise self.fail(f"{at}.model", str(err)) from None
        base = tuple(float(v) for v in d["base"])
        if base[2] < 0.0:
            raise self.fail(
                f"{at}.base[2]", f"{base[2]} m: the base is below the work surface (z = 0); "
                "the arms must stand at or above it (on a pedestal as tall as the table)"
            )  # fmt: skip
        if "yaw_deg" in d:
            T = yawed(base, float(d["yaw_deg"]))
        else:
            try:
                T = base_facing(base, (0.0, 0.0, 0.0))
            except ConfigError:
                raise self.fail(f"{at}.base", "the arm stands on the work centre") from None
        below = 0.0 if _on_table(base, surface) else -surface.table_height_m
        drop = base[2] - below
        if "pedestal_m" in d and abs(float(d["pedestal_m"]) - drop) > _LENGTH_TOL_M:
            on = "the table" if below == 0.0 and surface.is_table else "the floor"
            raise self.fail(
                f"{at}.pedestal_m", f"{float(d['pedestal_m'])} m, but the base stands "
                f"{drop:.3f} m above {on} it stands on: the pedestal must reach it"
            )  # fmt: skip
        payload = None
        if "payload_kg" in d:
            payload = float(d["payload_kg"])
            if not 0.0 < payload <= model.payload_kg + 1e-9:
                raise self.fail(
                    f"{at}.payload_kg", f"{payload} kg: the {model.name.upper()} carries up "
                    f"to {model.payload_kg} kg (more than 0)"
                )  # fmt: skip
        if "joint_limits_deg" in d:
            lo = np.radians([float(p[0]) for p in d["joint_limits_deg"]])
            hi = np.radians([float(p[1]) for p in d["joint_limits_deg"]])
            try:
                model = model.with_limits(lo, hi)
            except ConfigError:
                maker = ", ".join(
                    f"[{math.degrees(a):.0f}, {math.degrees(b):.0f}]"
                    for a, b in zip(model.lower_rad, model.upper_rad, strict=True)
                )
                raise self.fail(
                    f"{at}.joint_limits_deg", "each joint's [lower, upper] degrees, lower "
                    f"below upper and within the maker's: {maker}"
                ) from None  # fmt: skip
        if "limits" in d:
            model = speed_limits(self, f"{at}.limits", d["limits"], model)
        carries = model.payload_kg if payload is None else payload
        offer, masses = self.tools(at, d.get("tools"), carries, model)
        changer = None
        if "tool_changer" in d:
            changer, more = tool_changer(self, f"{at}.tool_changer", d["tool_changer"],
                                         carries, (model, T))  # fmt: skip
            masses += more
        return _Arm(model, T, pedestal_radius_m(model), payload, offer, masses, changer)

    def tools(
        self, at: Where, items: list[Any] | None, payload: float, model: ArmModel
    ) -> tuple[tuple[str, ...] | None, list[tuple[str, float, Where]]]:
        if items is None:
            return None, []
        specs: list[str] = []
        masses: list[tuple[str, float, Where]] = []
        for k, item in enumerate(items):
            where = f"{at}.tools[{k}]"
            spec = item if isinstance(item, str) else item["tool"]
            try:
                tool: Tool = make_tool(spec)
            except ConfigError as err:
                raise self.fail(where, str(err)) from None
            mass = _tool_mass(tool) if isinstance(item, str) else float(item["mass_kg"])
            if not isinstance(item, str):
                if mass < 0.0:
                    raise self.fail(f"{where}.mass_kg", f"{mass} kg: a mass is not negative")
                masses.append((tool.spec, mass, where))
            if mass > payload:
                raise self.fail(
                    where, f"the {tool.label} weighs {mass:.3f} kg, more than the arm's "
                    f"payload ({payload} kg, {model.name.upper()}): it cannot carry it"
                )  # fmt: skip
            if tool.spec in specs:
                raise self.fail(where, f"tool {tool.spec} is on offer twice")
            specs.append(tool.spec)
        return tuple(specs), masses

    def check_bases_apart(self, arms: Mapping[str, _Arm]) -> None:
        names = list(arms)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                pa, pb = arms[a].T_world_base[:3, 3], arms[b].T_world_base[:3, 3]
                apart = float(np.hypot(*(pa[:2] - pb[:2])))
                need = arms[a].pedestal_radius_m + arms[b].pedestal_radius_m
                if apart < need:
                    raise self.fail(
                        f"arms.{b}.base", f"inside arm {a}'s base: the bases stand "
                        f"{apart:.3f} m apart, their pedestals need {need:.3f} m"
                    )  # fmt: skip

    def obstacles(
        self, items: list[Mapping[str, Any]], arms: Mapping[str, _Arm], surface: Surface
    ) -> tuple[tuple[Obstacle, ...], tuple[MeshObstacle, ...]]:
        """The boxes and the meshes of ``obstacles``, each in the file's order."""
        pedestals = []
        for name, arm in arms.items():
            base = tuple(float(v) for v in arm.T_world_base[:3, 3])
            below = 0.0 if _on_table(base, surface) else -surface.table_height_m
            pedestals.append((name, arm.T_world_base, arm.pedestal_radius_m, base[2] - below))
        boxes, meshes = [], []
        for k, d in enumerate(items):
            if "mesh" in d:
                meshes.append(mesh_obstacle(self, f"obstacles[{k}]", d, self.folder, pedestals))
            else:
                boxes.append(self.obstacle(k, d, arms))
        return tuple(boxes), tuple(meshes)

    def obstacle(self, k: int, d: Mapping[str, Any], arms: Mapping[str, _Arm]) -> Obstacle:
        where = f"obstacles[{k}]"
        size = np.array([float(v) for v in d["size_m"]])
        if np.any(size <= 0.0):
            raise self.fail(f"{where}.size_m", "a box's three sizes are above 0 (metres)")
        T = yawed(tuple(float(v) for v in d["centre_m"]), float(d.get("yaw_deg", 0.0)))
        half = 0.5 * size
        for name, arm in arms.items():
            p = arm.T_world_base[:3, 3]
            local = T[:3, :3].T @ (p - T[:3, 3])
            gap = np.maximum(np.abs(local[:2]) - half[:2], 0.0)
            below_top = local[2] - half[2] <= 0.0  # the pedestal reaches up to the base
            if below_top and float(np.hypot(*gap)) < arm.pedestal_radius_m:
                raise self.fail(where, f"the box stands in arm {name}'s base or pedestal")
        return Obstacle(str(d.get("name", f"obstacle {k}")), T, half)

    def region(
        self, k: int, corners: list[list[float]], surface: Surface
    ) -> tuple[float, float, float, float]:
        where = f"staging[{k}]"
        x0, y0, x1, y1 = self.rectangle(corners, where)
        if surface.outline is not None:
            a0, b0, a1, b1 = surface.outline
            if x0 < a0 - 1e-9 or y0 < b0 - 1e-9 or x1 > a1 + 1e-9 or y1 > b1 + 1e-9:
                raise self.fail(where, "a staging region lies on the table (within its outline)")
        return x0, y0, x1, y1


@dataclass(eq=False)
class _Arm:
    """One arm as read: its model (with the cell's limits), base pose, pedestal, the
    payload the cell gives (None: the model's), its tools (None: the default offer),
    the tool masses the file gives and its tool changer (None: none)."""

    model: ArmModel
    T_world_base: np.ndarray
    pedestal_radius_m: float
    payload_kg: float | None
    offer: tuple[str, ...] | None
    tool_masses: list[tuple[str, float, Where]]
    changer: ToolChanger | None = None


def _tool_mass(tool: Tool) -> float:
    return tool_mass_kg(tool)


def _on_table(base: tuple[float, ...], surface: Surface) -> bool:
    if surface.outline is None:
        return True  # the floor is everywhere
    x0, y0, x1, y1 = surface.outline
    return x0 <= base[0] <= x1 and y0 <= base[1] <= y1


def _where(error: ValidationError) -> Where:
    out = ""
    for key in error.absolute_path:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out


def _schema_text(error: ValidationError) -> str:
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        known = sorted(error.schema.get("properties", {}))
        pattern = error.schema.get("patternProperties")
        unknown = sorted(k for k in error.instance if k not in known)
        if pattern and not known:
            return f"{error.message}"
        return f"unknown key {unknown[0]!r}; the keys here are: {', '.join(known)}"
    if error.validator in ("minProperties", "maxProperties") and isinstance(error.instance, dict):
        return f"a cell has two arms, by name; this one has {len(error.instance)}"
    if error.validator == "required":
        return str(error.message).replace("is a required property", "is missing")
    return str(error.message)
