"""Where a plan's blueprint is: stored relative to the plan file, its absolute path beside it.

Since format 2.3 a plan names the files it was made from (``source``, and each
``parts[].source``) relative to the folder of the plan file, with the absolute
path as ``source_abs``: ``cd out/table && furniplan export plan.json`` finds
``../../examples/table``, and so does a reader anywhere else. A reader tries the
path relative to the plan file first, then the absolute path. Files before 2.3
stored the path as given when planning (relative to the folder the command ran
in) and read as before.

A plan written without a file to go in (``plan_to_dict``) stores both as the
absolute path.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

PLAN_RELATIVE_FROM = (2, 3)
"""The first format version whose sources are relative to the plan file."""

LOCATION_KEYS = ("source", "source_abs")
"""The keys of a record that say where its file is (not part of the plan's id)."""


def _version(text: object) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in str(text).split("."))
    except ValueError:
        return (0,)


def stored_location(source: str, plan_file: Path | None) -> dict[str, str]:
    """``source`` (a path as loaded: absolute, or relative to the working folder) as a
    plan file stores it: ``source`` relative to ``plan_file``'s folder (absolute when
    there is no file, or no relative path, as across Windows drives) and
    ``source_abs``. An empty source (an assembly made in memory) stays empty."""
    if not source:
        return {"source": source, "source_abs": source}
    absolute = Path(os.path.abspath(source))
    if plan_file is None:
        return {"source": str(absolute), "source_abs": str(absolute)}
    try:
        relative = os.path.relpath(absolute, os.path.abspath(Path(plan_file).parent))
    except ValueError:
        return {"source": str(absolute), "source_abs": str(absolute)}
    return {"source": Path(relative).as_posix(), "source_abs": str(absolute)}


def with_stored_locations(data: dict[str, Any], plan_file: Path | None) -> dict[str, Any]:
    """``data`` (a plan dict whose sources are as loaded) with its sources as a plan file
    at ``plan_file`` stores them (``stored_location``); ``data`` itself is changed."""
    data.update(stored_location(str(data.get("source", "")), plan_file))
    for part in data.get("parts") or []:
        part.update(stored_location(str(part.get("source", "")), plan_file))
    return data


def _found(record: dict[str, Any], plan_dir: Path) -> str:
    """The usable path of one record's file: beside the plan first, then absolute; when
    neither is there, the absolute path (the message then names it)."""
    source, absolute = str(record.get("source", "")), record.get("source_abs")
    if not source:
        return source
    candidates = [source if os.path.isabs(source) else os.path.normpath(plan_dir / source)]
    if isinstance(absolute, str) and absolute:
        candidates.append(absolute)
    for candidate in candidates:
        if os.path.exists(candidate):
            return candidate
    return candidates[-1]


def with_usable_locations(data: dict[str, Any], plan_file: Path) -> dict[str, Any]:
    """The plan dict ``data``, read from ``plan_file``, with each source a path that
    opens from here (relative to the working folder, or absolute). Files before 2.3
    are returned as they are: their paths were relative to the working folder."""
    if _version(data.get("format_version")) < PLAN_RELATIVE_FROM:
        return data
    plan_dir = Path(plan_file).parent
    out = copy.copy(data)
    out["source"] = _found(data, plan_dir)
    if isinstance(data.get("parts"), list):
        out["parts"] = [
            dict(p, source=_found(p, plan_dir)) if isinstance(p, dict) else p for p in data["parts"]
        ]
    return out
