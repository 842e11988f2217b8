"""Checking a plan.json against the format's JSON Schema (``furniplan/data/plan.schema.json``)."""

from __future__ import annotations

import json
from functools import cache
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
    schema = plan_schema()
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)  # type: ignore[no-any-return]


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
