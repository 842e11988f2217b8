"""Plans of older format versions, in the current form (``in_current_form``).

Before 3.2 a plan had no tool changes: each arm kept the one tool of
``workcell.tools`` all plan long; a 3.1 file reads as it is.

Before 3.1 a plan did not record a ``--scale`` factor, the parts' density or the
cups' vacuum: its model was at the size of its files (``scale.factor`` 1), its parts
of particle board, 700 kg/m³, and its cups without a force limit, as every plan
before 3.1 was made.

Before 3.0 the tool events were ``suction_on`` and ``suction_off`` for every tool
(parallel jaws closing were written ``suction_on``); they read as ``grip`` and
``ungrip``. Files before 3.0 did not record the blueprint's scale at the top level:
they read with the unit of their ``blueprint`` record, when they have one.
Files before 2.2 did not name the part a step's holder grips, nor why a step goes
unheld: they read with the last part the holder took by the step's start.

Up to 2.0 a part's frame had the world's axes at the part's final pose: when a
plan turned the assembly (``disassembly.T_world_assembly`` with rotation R),
the meshes were turned with it. Since 2.1 the part frame is fixed to the body
(the mesh's frame as loaded), so that old frame O and the body frame B share
their origin and ``T_O_B = [[R, 0], [0, 1]]``: a grasp ``T_O_tcp`` becomes
``T_B_tcp = [[Rᵀ, 0], [0, 1]] @ T_O_tcp`` and a part pose ``T_world_O`` becomes
``T_world_B = T_world_O @ [[R, 0], [0, 1]]``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

WORLD_AXES_PART_FRAME = ("1.0", "2.0")
"""Format versions whose part frame has the world's axes at the final pose."""
EVENTS_RENAMED = {"suction_on": "grip", "suction_off": "ungrip"}
"""Tool event kinds before 3.0 → their 3.0 names."""
UNRECORDED = "not recorded: plan files before format 2.2 did not say"
DENSITY_BEFORE_3_1 = 700.0
"""kg/m³: the parts' density of every plan made before 3.1 recorded it."""


def in_current_form(d: dict[str, Any]) -> dict[str, Any]:
    """The plan dict ``d`` as a 3.2 (or 3.1) file says it: part-frame values in the body frame
    (``in_body_frames``), tool events ``grip``/``ungrip``, the blueprint's ``scale``
    with its factor and the parts' density. ``d`` itself for a 3.1 file; else a copy,
    ``d`` unchanged."""
    version = d.get("format_version")
    if version in ("3.1", "3.2"):  # 3.2 only adds tool changes: a 3.1 file has none
        return d
    if version == "3.0":
        return _as_3_1(d)
    out = dict(in_body_frames(d))
    out["events"] = [dict(e, kind=EVENTS_RENAMED.get(e["kind"], e["kind"])) for e in d["events"]]
    units = (d.get("blueprint") or {}).get("units_in_file")
    out["scale"] = None if units is None else {"units_in_file": units}
    out["steps"] = [dict(step) for step in out["steps"]]
    for step in out["steps"]:
        step.setdefault("held_part", _held_then(out, step))
        step.setdefault("unheld", UNRECORDED if step["hold_arm"] is None else "")
    return _as_3_1(out)


def _as_3_1(d: dict[str, Any]) -> dict[str, Any]:
    """A 3.0-form dict with what 3.1 added: the model at its files' size, 700 kg/m³,
    no vacuum."""
    scale = d.get("scale")
    factored = None if scale is None else {**scale, "factor": 1.0}
    return {**d, "density_kg_m3": DENSITY_BEFORE_3_1, "vacuum_kpa": None, "scale": factored}


def _held_then(d: dict[str, Any], step: dict[str, Any]) -> str | None:
    """The part a step's holder holds, in older files that did not name it: the last
    part its arm took hold of by the step's start."""
    by_then = [e for e in d["events"] if e["time_s"] <= step["start_s"] + 1e-6]
    gripped = [e["part"] for e in by_then
               if e["arm"] == step["hold_arm"] and e["kind"] in ("hold", "grip")]  # fmt: skip
    return gripped[-1] if gripped and step["hold_arm"] is not None else None


def in_body_frames(d: dict[str, Any]) -> dict[str, Any]:
    """The plan dict ``d`` with every part-frame value in the body frame: ``d`` itself
    when it already is (2.1, or a plan that did not turn the assembly), else a copy."""
    seq = d.get("disassembly")
    if d.get("format_version") not in WORLD_AXES_PART_FRAME or not seq:
        return d
    R = np.asarray(seq["T_world_assembly"], dtype=float)[:3, :3]
    if np.array_equal(R, np.eye(3)):
        return d
    T_old_body = np.eye(4)
    T_old_body[:3, :3] = R
    T_body_old = T_old_body.T  # a pure rotation: its inverse is its transpose
    out = copy.deepcopy(d)
    for path in out["disassembly"]["paths"]:
        path["removal_poses"] = (np.asarray(path["removal_poses"], float) @ T_old_body).tolist()
    for step in out["steps"]:
        grasp = step["grasp"]
        grasp["T_part_tcp"] = (T_body_old @ np.asarray(grasp["T_part_tcp"], float)).tolist()
        step["T_world_staged"] = (np.asarray(step["T_world_staged"], float) @ T_old_body).tolist()
    for part in out.get("parts") or []:
        if part.get("T_world_final") is not None:
            part["T_world_final"] = (np.asarray(part["T_world_final"], float) @ T_old_body).tolist()
        if part.get("T_world_staged") is not None:
            part["T_world_staged"] = (
                np.asarray(part["T_world_staged"], float) @ T_old_body
            ).tolist()
        if part.get("grasp") is not None:
            T = np.asarray(part["grasp"]["T_part_tcp"], float)
            part["grasp"]["T_part_tcp"] = (T_body_old @ T).tolist()
    return out
