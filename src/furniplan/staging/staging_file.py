"""Staging files: the parts' start poses given as JSON (``--staging FILE``), read and
checked, and written in the form they are read."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly

# A part lying on the floor: its height may be off by this much from exact (z = 0).
_FLOOR_TOL_M = 1.0e-3


def load_staging(
    path: str | Path, assembly: Assembly, *, required: Sequence[str] | None = None
) -> dict[str, NDArray[np.float64]]:
    """Staging poses from a JSON file: part name → (4, 4) ``T_world_part``, metres.

    Each entry is ``{"position": [x, y, z], "quaternion_wxyz": [w, x, y, z]}`` or
    ``{"T_world_part": 4 × 4 nested list}``. ``required`` (default: every
    part of the assembly) must all be present. Raises ``BlueprintError``
    naming the file, the part and what to do.
    """
    path = Path(path)
    where = f"staging file {path}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BlueprintError(
            f"{where}: no such file; give the path of a JSON staging file"
        ) from None
    except json.JSONDecodeError as e:
        raise BlueprintError(
            f"{where}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})"
        ) from None
    except (OSError, UnicodeDecodeError) as e:
        raise BlueprintError(f"{where}: cannot be read ({e})") from None
    if not isinstance(data, dict):
        raise BlueprintError(
            f"{where}: expected a JSON object mapping part names to poses, "
            f"got {type(data).__name__}"
        )
    names = set(assembly.names)
    unknown = sorted(set(data) - names)
    if unknown:
        raise BlueprintError(
            f"{where}: unknown part {', '.join(map(repr, unknown))}; "
            f"the parts are: {', '.join(assembly.names)}"
        )
    wanted = assembly.names if required is None else tuple(required)
    missing = [n for n in wanted if n not in data]
    if missing:
        raise BlueprintError(
            f"{where}: no pose for part {', '.join(map(repr, missing))}; give a pose for every part"
        )
    poses = {}
    for name, entry in data.items():
        T = _entry_pose(f"{where}, part {name!r}", entry)
        part = assembly.part(name)
        lowest = float((part.mesh.vertices @ T[:3, :3].T)[:, 2].min() + T[2, 3])
        if lowest < -_FLOOR_TOL_M:
            raise BlueprintError(
                f"{where}, part {name!r}: at this pose the part reaches {-lowest * 1e3:.1f} mm "
                "below the floor (z = 0); raise it (positions are in metres)"
            )
        poses[name] = T
    return poses


def save_staging(path: str | Path, poses: Mapping[str, NDArray[np.float64]]) -> None:
    """Write poses in the position + ``quaternion_wxyz`` form ``load_staging`` reads."""
    out = {}
    for name, T in poses.items():
        q = trimesh.transformations.quaternion_from_matrix(T)  # (w, x, y, z)
        out[name] = {
            "position": [float(x) for x in T[:3, 3]],
            "quaternion_wxyz": [float(x) for x in q],
        }
    Path(path).write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")


def _entry_pose(where: str, entry: object) -> NDArray[np.float64]:
    """The (4, 4) pose of one staging-file entry, checked."""
    forms = 'give either "T_world_part" (4 × 4) or "position" and "quaternion_wxyz"'
    if not isinstance(entry, dict):
        raise BlueprintError(f"{where}: expected an object; {forms}")
    if "T_world_part" in entry:
        if {"position", "quaternion_wxyz"} & set(entry):
            raise BlueprintError(f"{where}: both a matrix and a position/quaternion; {forms}")
        T = _numbers(where, "T_world_part", entry["T_world_part"], (4, 4))
        if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
            raise BlueprintError(f'{where}: the last row of "T_world_part" must be 0 0 0 1')
        R = T[:3, :3]
        err = float(np.abs(R.T @ R - np.eye(3)).max())
        if err > 1e-6 or np.linalg.det(R) < 0.0:
            raise BlueprintError(
                f'{where}: the rotation part of "T_world_part" is not a rotation '
                f"(orthonormality error {err:.2g}, determinant {np.linalg.det(R):.3g}); "
                "give a proper rigid transform"
            )
        return T
    missing = [k for k in ("position", "quaternion_wxyz") if k not in entry]
    if missing:
        raise BlueprintError(f"{where}: missing {', '.join(map(repr, missing))}; {forms}")
    extra = sorted(set(entry) - {"position", "quaternion_wxyz"})
    if extra:
        raise BlueprintError(f"{where}: unknown key {', '.join(map(repr, extra))}; {forms}")
    p = _numbers(where, "position", entry["position"], (3,))
    q = _numbers(where, "quaternion_wxyz", entry["quaternion_wxyz"], (4,))
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > 1e-3:
        raise BlueprintError(
            f'{where}: "quaternion_wxyz" has length {norm:.4g}, not 1; give a unit quaternion '
            "(w, x, y, z)"
        )
    T = trimesh.transformations.quaternion_matrix(q / norm)
    T[:3, 3] = p
    return np.asarray(T, dtype=float)


def _numbers(where: str, key: str, value: object, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``value`` as a finite float array of ``shape``, or a BlueprintError."""
    want = " × ".join(map(str, shape))
    try:
        if _has_non_number(value):
            raise ValueError
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise BlueprintError(f'{where}: "{key}" must hold {want} numbers, got {value!r}') from None
    if arr.shape != shape:
        raise BlueprintError(
            f'{where}: "{key}" must hold {want} numbers, got shape '
            f"{' × '.join(map(str, arr.shape)) or 'scalar'}"
        )
    if not np.isfinite(arr).all():
        raise BlueprintError(f'{where}: "{key}" holds a non-finite number')
    return arr


def _has_non_number(value: object) -> bool:
    """True for strings, booleans and None anywhere in nested lists (numpy would accept some)."""
    if isinstance(value, list):
        return any(_has_non_number(v) for v in value)
    return isinstance(value, bool) or not isinstance(value, int | float)
