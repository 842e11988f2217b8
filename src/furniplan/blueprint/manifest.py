"""ASAP / Assemble-Them-All pose manifests (``config.json``).

The manifest maps a part id to its states; ``final_state`` is the assembled
pose ``[x, y, z, rx, ry, rz]``: a translation in file units and extrinsic x-y-z
Euler angles in radians. The mesh ``<id>.<ext>`` beside it is moved by that pose.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import BlueprintError

MANIFEST_NAME = "config.json"


def read_manifest(path: Path) -> dict[str, NDArray[np.float64]]:
    """Part id -> (4, 4) final pose in file units, from the manifest at ``path``."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BlueprintError(f"{path}: cannot read the pose manifest ({exc}).") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise BlueprintError(
            f"{path}: the pose manifest is not valid JSON (line {exc.lineno}, column "
            f"{exc.colno}: {exc.msg}). Fix the file."
        ) from exc
    example = '{"<part id>": {"final_state": [x, y, z, rx, ry, rz]}}'
    if not isinstance(data, dict) or not data:
        raise BlueprintError(
            f"{path}: the pose manifest must be a non-empty JSON object like {example}."
        )
    poses = {}
    for part_id, entry in data.items():
        state = entry.get("final_state") if isinstance(entry, dict) else None
        if state is None:
            raise BlueprintError(
                f"{path}: part {part_id!r} has no 'final_state'; each entry must look like "
                f"{example}."
            )
        poses[str(part_id)] = _pose(path, str(part_id), state)
    return poses


def _pose(path: Path, part_id: str, state: object) -> NDArray[np.float64]:
    valid = (
        isinstance(state, list)
        and len(state) == 6
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in state)
        and all(math.isfinite(v) for v in state)
    )
    if not valid:
        raise BlueprintError(
            f"{path}: part {part_id!r} has final_state {state!r}; it must be six finite numbers "
            "[x, y, z, rx, ry, rz] (translation, then extrinsic x-y-z Euler angles in radians)."
        )
    values = np.asarray(state, dtype=float)
    T = np.eye(4)
    from scipy.spatial.transform import Rotation  # here: naming the manifest needs none

    T[:3, :3] = Rotation.from_euler("xyz", values[3:]).as_matrix()
    T[:3, 3] = values[:3]
    return T
