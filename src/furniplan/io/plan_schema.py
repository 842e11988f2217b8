"""Checking a plan.json against the format's JSON Schema (``furniplan/data/plan.schema.json``)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from functools import cache, partial
from importlib.resources import files
from typing import Any

import jsonschema

from furniplan.errors import BlueprintError


@cache
def plan_schema() -> dict[str, Any]:
    """The JSON Schema of plan.json, as shipped in the package."""
    text = files("furniplan").joinpath("data/plan.schema.json").read_text(encoding="utf-8")
    schema: dict[str, Any] = json.loads(text)
    return schema


@cache
def _validator() -> jsonschema.protocols.Validator:
    # The shipped schema is checked against its metaschema by the tests, not on every read.
    schema = plan_schema()
    cls = jsonschema.validators.validator_for(schema)
    fast = jsonschema.validators.extend(cls, {"items": partial(_items, cls.VALIDATORS["items"])})
    return fast(schema)  # type: ignore[no-any-return]


Check = Callable[[Any], bool]


def _items(
    items_of: Callable[..., Iterator[Any]],
    validator: Any,
    items: Any,
    instance: Any,
    schema: dict[str, Any],
) -> Iterator[Any]:
    """The schema's ``items`` (``items_of``), the long arrays of numbers (joint rows, times) first
    tested whole by a plain predicate: when it passes, the schema finds no error in
    them either; when it fails, the schema's own check names the first."""
    quick = _quick_check(items) if "prefixItems" not in schema else None
    if quick is not None and type(instance) is list and all(map(quick, instance)):
        return
    yield from items_of(validator, items, instance, schema)


def _quick_check(schema: Any) -> Check | None:
    """A predicate true exactly where ``schema`` finds no error, for a number or an
    array of them (nested, with bounds on its length); None for any other schema.
    JSON numbers are ints and floats (a bool is not a number)."""
    if schema == {"type": "number"}:
        return _is_number
    if not isinstance(schema, dict) or schema.get("type") != "array" or "items" not in schema:
        return None
    if not set(schema) <= {"type", "items", "minItems", "maxItems"}:
        return None
    inner = _quick_check(schema["items"])
    if inner is None:
        return None
    least, most = schema.get("minItems", 0), schema.get("maxItems", math.inf)
    return lambda x: type(x) is list and least <= len(x) <= most and all(map(inner, x))


def _is_number(x: Any) -> bool:
    return type(x) is float or type(x) is int


def _where(path: Any) -> str:
    return "/" + "/".join(str(p) for p in path)


def validate_plan_json(data: Any) -> None:
    """Raise ``BlueprintError`` naming the failing JSON path when ``data`` is not a valid plan.

    Beyond the schema: every segment has one joint row per time and strictly
    increasing times.
    """
    error = jsonschema.exceptions.best_match(_validator().iter_errors(data))
    if error is not None:
        raise BlueprintError(
            f"plan JSON does not follow the format at {_where(error.absolute_path)}: "
            f"{error.message}"
        )
    for i, step in enumerate(data["steps"]):
        for j, seg in enumerate(step["segments"]):
            where = f"/steps/{i}/segments/{j}"
            times = seg["times_s"]
            if len(times) != len(seg["q_rad"]):
                raise BlueprintError(
                    f"plan JSON at {where}: {len(times)} times but {len(seg['q_rad'])} joint rows"
                )
            if any(b <= a for a, b in zip(times, times[1:], strict=False)):
                raise BlueprintError(f"plan JSON at {where}/times_s: times must increase")
