"""The JSON form of plans: ``Plan`` and ``DisassemblyPlan`` to and from plain dicts.

Poses are written as 4×4 row-major nested lists (``T_world_part`` maps part to
world coordinates); lengths are metres, angles radians, times seconds. The
format carries ``format_version``; see docs/plan-format.md, and the JSON
Schema ``furniplan/data/plan.schema.json`` that ``read_plan`` checks files against.

``plan_from_dict(plan_to_dict(plan))`` reproduces ``plan`` exactly. Records
derived from the assembly (``assembly_record``, ``parts``, ``assembly_order``)
are written for people and other programs; reading ignores them.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from furniplan.blueprint.units import UNIT_SCALES_M
from furniplan.config import CUP_DIAMETER_M, TOOL_LENGTH_M
from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly
from furniplan.io.disassembly_json import as_array, disassembly_from_dict, disassembly_to_dict
from furniplan.io.json_rows import rows_json
from furniplan.io.plan_checks import MAX_PLAN_BYTES, check_bounds, check_meaning
from furniplan.io.plan_paths import LOCATION_KEYS, with_stored_locations, with_usable_locations
from furniplan.io.plan_records import (
    change_dict,
    event_from,
    grasp_dict,
    grasp_from,
    segment_dict,
    segment_from,
    tool_choice_dict,
    tool_choice_from,
    wall_dict,
    wall_from,
)
from furniplan.io.plan_versions import in_current_form
from furniplan.output.files import write_atomic
from furniplan.plan import (
    PLAN_FORMAT_VERSION,
    READABLE_VERSIONS,
    Plan,
    Step,
)

UNITS = {
    "length": "m",
    "angle": "rad",
    "time": "s",
    "pose": "4x4 row-major homogeneous matrix; T_a_b maps b coordinates into frame a",
}
FRAMES = {
    "world": "metres, z up, floor z = 0, the assembly centred on x = y = 0 as planned "
    "(after disassembly.T_world_assembly); arm A near +x, arm B near -x",
    "part": "fixed to the body: origin at the part's volume centroid, axes those of the "
    "blueprint's world as loaded (before disassembly.T_world_assembly); T_world_part poses "
    "carry the part's full rotation",
    "base": "an arm's DH base frame (ur-analytic-ik convention)",
    "tcp": "suction: centre of the cup face, z out of the cup into the part held; "
    "parallel jaws: midway between the pads, x the grasp axis (pad to pad), z the approach",
}

"""Format versions ``read_plan`` reads (1.x: the suction cup of workcell.tool on both arms)."""


def _tools_record(plan: Plan) -> dict[str, Any]:
    """Arm → tool record; arms without one carry the plan's suction cup."""
    cup = {
        "name": "suction",
        "kind": "suction",
        "length_m": plan.tool_length_m,
        "cup_diameter_m": plan.cup_diameter_m,
    }
    return {a: dict(plan.tools.get(a, cup)) for a in plan.T_world_base}


def _up_axis(T_world_cad: np.ndarray) -> str | None:
    """The CAD axis that became world +z, when it is one of x, y, z."""
    row = T_world_cad[2, :3] / max(float(np.linalg.norm(T_world_cad[2, :3])), 1e-300)
    j = int(np.argmax(np.abs(row)))
    return "xyz"[j] if np.isclose(row[j], 1.0, atol=1e-9) else None


def assembly_record(assembly: Assembly, plan: Plan) -> dict[str, Any]:
    """The blueprint as loaded and each part's records (source, final and staged pose, grasp).

    Final poses are those of the plan's world (the finishing paths' last pose
    when the plan has a sequence, which includes ``T_world_assembly``).
    """
    steps = {st.part: st for st in plan.steps}
    parts = []
    for p in assembly.parts:
        final = p.T_world_part
        if plan.disassembly is not None and p.name in plan.disassembly.removal_order:
            final = plan.disassembly.final_pose(p.name)
        st = steps.get(p.name)
        parts.append(
            {
                "name": p.name,
                "source": p.source,
                "volume_m3": p.volume_m3,
                "thickness_m": p.thickness_m,
                "T_world_final": np.asarray(final).tolist(),
                "T_world_staged": None if st is None else st.T_world_staged.tolist(),
                "grasp": None if st is None else grasp_dict(st.grasp),
                "arm": None if st is None else st.arm,
            }
        )
    return {
        "blueprint": {
            "units_in_file": assembly.units,
            "up_in_file": _up_axis(assembly.T_world_cad),
            "T_world_cad": assembly.T_world_cad.tolist(),
        },
        "parts": parts,
    }


def plan_to_dict(
    plan: Plan, assembly: Assembly | None = None, plan_file: Path | None = None
) -> dict[str, Any]:
    """The JSON form of ``plan``; with ``assembly``, also the per-part records.

    plan_file: where the dict is to be written; the blueprint's paths are stored
        relative to its folder, with their absolute paths beside them (without
        one, both are absolute: ``plan_paths``).
    """
    reason, *details = plan.reason.split("\n") if plan.reason else [""]
    out: dict[str, Any] = {
        "format": "furniplan-plan",
        "format_version": PLAN_FORMAT_VERSION,
        "units": dict(UNITS),
        "frames": dict(FRAMES),
        "status": plan.status,
        "reason": reason,
        "details": details,
        "assembly": plan.assembly,
        "source": plan.source,
        "workcell": {
            "arm_model": plan.arm_model,
            "arm_models": {a: plan.model_of(a) for a in plan.T_world_base},
            "floor_z": 0.0,
            "T_world_base": {k: v.tolist() for k, v in plan.T_world_base.items()},
            "tool": {"length_m": plan.tool_length_m, "cup_diameter_m": plan.cup_diameter_m},
            "tools": _tools_record(plan),
        }
        | ({} if plan.cell is None else {"cell": plan.cell})
        | ({"arm_tools": _arm_tools_record(plan)} if plan.arm_tools else {}),
        "disassembly": None if plan.disassembly is None else disassembly_to_dict(plan.disassembly),
        "steps": [
            {
                "index": st.index,
                "part": st.part,
                "arm": st.arm,
                "hold_arm": st.hold_arm,
                "held_part": st.held_part,
                "unheld": st.unheld,
                "fasten": st.fasten,
                "grasp": grasp_dict(st.grasp),
                "T_world_staged": st.T_world_staged.tolist(),
                "start_s": st.start_s,
                "end_s": st.end_s,
                "segments": [segment_dict(s) for s in st.segments],
            }
            | ({} if st.staged_tip_deg is None else {"staged_tip_deg": st.staged_tip_deg})
            | ({"rack": [wall_dict(w) for w in st.rack]} if st.rack else {})
            | ({"tools": dict(st.tools)} if st.tools else {})
            for st in plan.steps
        ],
        "events": [
            {"time_s": e.time_s, "arm": e.arm, "kind": e.kind, "part": e.part}
            | ({"width_m": e.width_m} if e.width_m else {})
            | (change_dict(e) if e.kind == "tool_change" else {})
            for e in plan.events
        ],
        "stats": dict(plan.stats),
        "tool_choice": tool_choice_dict(plan.tool_choice),
        "scale": _scale_dict(plan.blueprint_units, plan.blueprint_scale),
        "density_kg_m3": plan.density_kg_m3,
        "vacuum_kpa": plan.vacuum_kpa,
    }
    if plan.disassembly is not None:
        out["assembly_order"] = list(plan.disassembly.assembly_order)
    if assembly is not None:
        out.update(assembly_record(assembly, plan))
    with_stored_locations(out, plan_file)
    out["plan_id"] = plan_id_of(out)
    return out


def _measured(key: str) -> bool:
    """Stats that are measured seconds (they differ run to run; the plan does not)."""
    return key.endswith("_s")


def plan_id_of(data: dict[str, Any]) -> str:
    """The plan's id: 16 hex digits of SHA-256 over its JSON form, without ``plan_id``,
    the measured times in ``stats`` and where the blueprint's files are (``source``,
    ``source_abs``, of the plan and its parts). Every file written with the plan
    carries it; the same input and seed give the same id, wherever it is written."""
    content = {k: v for k, v in data.items() if k != "plan_id" and k not in LOCATION_KEYS}
    if isinstance(content.get("parts"), list):
        content["parts"] = [
            {k: v for k, v in p.items() if k not in LOCATION_KEYS} if isinstance(p, dict) else p
            for p in content["parts"]
        ]
    content["stats"] = {k: v for k, v in data.get("stats", {}).items() if not _measured(k)}
    if isinstance(content.get("disassembly"), dict):
        seq = dict(content["disassembly"])
        seq["stats"] = {k: v for k, v in seq.get("stats", {}).items() if k != "time_s"}
        content["disassembly"] = seq
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def plan_id(plan: Plan, assembly: Assembly | None = None) -> str:
    """The id plan.json of ``plan`` (written with ``assembly``) carries."""
    return str(plan_to_dict(plan, assembly)["plan_id"])


def _scale_dict(units: str | None, factor: float) -> dict[str, Any] | None:
    """The blueprint's scale as 3.1 records it: its unit, metres per unit, and the
    factor ``--scale`` enlarged it by."""
    if units is None:
        return None
    return {"units_in_file": units, "m_per_unit": UNIT_SCALES_M[units], "factor": factor}


def plan_from_dict(d: dict[str, Any]) -> Plan:
    """The plan of a 3.2 dict, or of an older one (in the current form first,
    ``plan_versions``; a 1.x plan's one suction tool on every arm)."""
    d = in_current_form(d)
    tool = d["workcell"].get("tool", {})
    tools = {a: dict(t) for a, t in d["workcell"].get("tools", {}).items()}
    return Plan(
        status=d["status"],
        reason="\n".join([d["reason"], *d.get("details", [])]),
        assembly=d["assembly"],
        source=d["source"],
        arm_model=d["workcell"]["arm_model"],
        # Before 2.3 every arm is of the one ``arm_model``.
        arm_models=dict(d["workcell"].get("arm_models", {})),
        cell=d["workcell"].get("cell"),
        T_world_base={k: as_array(v) for k, v in d["workcell"]["T_world_base"].items()},
        disassembly=None if d["disassembly"] is None else disassembly_from_dict(d["disassembly"]),
        steps=tuple(
            Step(
                index=st["index"],
                part=st["part"],
                arm=st["arm"],
                hold_arm=st["hold_arm"],
                grasp=grasp_from(st["grasp"]),
                T_world_staged=as_array(st["T_world_staged"]),
                segments=tuple(segment_from(s) for s in st["segments"]),
                start_s=float(st["start_s"]),
                end_s=float(st["end_s"]),
                held_part=st["held_part"],
                unheld=st["unheld"],
                fasten=st.get("fasten", ""),
                staged_tip_deg=st.get("staged_tip_deg"),
                rack=tuple(wall_from(w) for w in st.get("rack", [])),
                tools=dict(st.get("tools", {})),
            )
            for st in d["steps"]
        ),
        events=tuple(event_from(e) for e in d["events"]),
        stats={k: float(v) for k, v in d["stats"].items()},
        # Plans written before the tool was recorded used the default one.
        tool_length_m=float(tool.get("length_m", TOOL_LENGTH_M)),
        cup_diameter_m=float(tool.get("cup_diameter_m", CUP_DIAMETER_M)),
        tools=tools,
        tool_choice=tool_choice_from(d.get("tool_choice")),
        blueprint_units=None if d["scale"] is None else d["scale"]["units_in_file"],
        blueprint_scale=1.0 if d["scale"] is None else float(d["scale"]["factor"]),
        density_kg_m3=float(d["density_kg_m3"]),
        vacuum_kpa=None if d["vacuum_kpa"] is None else float(d["vacuum_kpa"]),
        arm_tools={
            a: {k: dict(r) for k, r in recs.items()}
            for a, recs in d["workcell"].get("arm_tools", {}).items()
        },  # fmt: skip
    )


def _arm_tools_record(plan: Plan) -> dict[str, Any]:
    """3.2: arm → every tool it carries, spec → record, in the order it takes them."""
    return {a: {k: dict(r) for k, r in recs.items()} for a, recs in plan.arm_tools.items()}


def plan_json(plan: Plan, assembly: Assembly | None = None, plan_file: Path | None = None) -> str:
    """The text of plan.json (to be written at ``plan_file``, see ``plan_to_dict``): one
    line per row of numbers, so joint tables stay readable."""
    return plan_json_text(plan_to_dict(plan, assembly, plan_file))


def plan_json_text(data: dict[str, Any]) -> str:
    """The text of plan.json holding ``data`` (a ``plan_to_dict``): indented, each row
    of numbers on one line (``json_rows``)."""
    return rows_json(data)


def write_plan(plan: Plan, path: Path, assembly: Assembly | None = None) -> Path:
    """Write ``plan`` as JSON (atomically) and return the path.

    With ``assembly`` (the one planned) the file also holds the per-part records.
    """
    return write_atomic(path, plan_json(plan, assembly, Path(path)))


def read_plan(path: Path) -> Plan:
    """Read a plan written by ``write_plan``; a bad file raises BlueprintError.

    The file may come from anywhere: it is refused, naming the JSON path, when
    it is too large, nested too deep, holds a non-finite number, breaks the
    schema, or names arms or parts the plan does not have (``plan_checks``).
    """
    data = read_plan_json(path)
    try:
        return plan_from_dict(data)
    except (KeyError, TypeError, ValueError) as e:
        raise BlueprintError(f"{path}: plan file is missing or has a bad field ({e})") from None


def read_plan_json(path: Path) -> dict[str, Any]:
    """The checked JSON object of the plan file at ``path`` (see ``read_plan``)."""
    path = Path(path)
    try:
        if not path.is_file():  # a folder, a FIFO, a device: never read
            what = "no such plan file" if not path.exists() else "not a regular file"
            raise BlueprintError(f"{path}: {what}; give the path of a plan.json")
        size = path.stat().st_size
        if size > MAX_PLAN_BYTES:
            raise BlueprintError(
                f"{path}: {size / 2**20:.0f} MiB, larger than the {MAX_PLAN_BYTES // 2**20} MiB "
                "a plan file may be"
            )
        data = json.loads(path.read_bytes())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BlueprintError(f"{path}: not a readable JSON plan ({e})") from None
    except RecursionError:
        raise BlueprintError(f"{path}: JSON nested too deeply; not a furniplan plan") from None
    if not isinstance(data, dict) or data.get("format") != "furniplan-plan":
        raise BlueprintError(f"{path}: not a furniplan plan (no 'format': 'furniplan-plan')")
    if data.get("format_version") not in READABLE_VERSIONS:
        raise BlueprintError(
            f"{path}: plan format version {data.get('format_version')!r}; this furniplan reads "
            f"{', '.join(READABLE_VERSIONS)}: re-run `furniplan plan` to remake it"
        )
    from furniplan.io.plan_schema import validate_plan_json

    try:
        check_bounds(data)
        validate_plan_json(data)
        check_meaning(data)
    except BlueprintError as e:
        raise BlueprintError(f"{path}: {e}") from None
    return with_usable_locations(data, path)
