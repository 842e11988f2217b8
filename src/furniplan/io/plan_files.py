"""Reading a written plan back together with the assembly it was made for."""

from __future__ import annotations

from pathlib import Path

from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly
from furniplan.io.plan_json import plan_from_dict, read_plan_json
from furniplan.plan import Plan


def load_plan_and_assembly(
    plan_path: Path, blueprint: Path | None = None, *, stored: bool = False
) -> tuple[Plan, Assembly]:
    """The plan in ``plan_path`` and its assembly, reloaded as the plan recorded it.

    blueprint: where the assembly's files are now, when they have moved since
        planning (default: the plan's ``source``).
    stored: read the assembly from the cache when it is kept there (the same
        ``Assembly``, its meshes ``StoredMesh``; ``blueprint/stored.py``), for a
        command that needs no mesh library; it is kept there when loaded.
    """
    data = read_plan_json(plan_path)
    try:
        plan = plan_from_dict(data)
    except (KeyError, TypeError, ValueError) as e:
        raise BlueprintError(f"{plan_path}: plan file has a bad field ({e})") from None
    record = data.get("blueprint") or {}
    source = Path(blueprint) if blueprint is not None else Path(plan.source)
    if not (source.is_dir() or source.is_file()):
        what = "is not there any more" if not source.exists() else "is not a file or folder"
        raise BlueprintError(
            f"{plan_path}: the plan's assembly {str(source)!r} {what}; "
            "give its current location with --blueprint PATH"
        )
    if blueprint is None:
        _check_part_sources(plan_path, data.get("parts") or [])
    units = plan.blueprint_units or record.get("units_in_file") or "auto"
    asked = (units, record.get("up_in_file") or "z", plan.blueprint_scale)
    assembly = _assembly(source, asked) if stored else _loaded(source, asked)
    if sorted(assembly.names) != sorted(p for p in _planned_parts(plan)):
        raise BlueprintError(
            f"{source}: its parts ({', '.join(assembly.names)}) are not the parts of the plan "
            f"{plan_path}; give the blueprint the plan was made for with --blueprint PATH"
        )
    for i, st in enumerate(plan.steps):
        if st.grasp.face_index >= len(assembly.part(st.part).planar_faces):
            raise BlueprintError(
                f"{plan_path}: plan JSON at /steps/{i}/grasp/face: part {st.part!r} has no "
                f"planar face {st.grasp.face_index}; give the blueprint the plan was made for"
            )
    return plan, assembly


def _assembly(source: Path, asked: tuple[str, str, float]) -> Assembly:
    """The assembly at ``source`` loaded with ``asked`` (units, up, scale): as kept in the
    cache when it is there (no mesh library loaded), else loaded and kept."""
    from furniplan.blueprint import store_assembly, stored_assembly

    found = stored_assembly(source, *asked)
    if found is not None:
        return found
    assembly = _loaded(source, asked)
    store_assembly(assembly, source, asked)
    return assembly


def _loaded(source: Path, asked: tuple[str, str, float]) -> Assembly:
    from furniplan.blueprint import load_assembly

    units, up, scale = asked
    return load_assembly(source, units=units, up=up, scale=scale)


def _check_part_sources(plan_path: Path, parts: list[dict]) -> None:
    """Each ``parts[].source`` is a mesh file that is there (the plan names what it read)."""
    from furniplan.blueprint.mesh_files import is_mesh_file

    for i, rec in enumerate(parts):
        src = Path(rec["source"])
        if not src.is_file():
            what = "no such file" if not src.exists() else "not a regular file"
        elif not is_mesh_file(src):
            what = "not a mesh file"
        else:
            continue
        raise BlueprintError(
            f"{plan_path}: plan JSON at /parts/{i}/source: {str(src)!r}: {what}; "
            "give the assembly's files with --blueprint PATH"
        )


def _planned_parts(plan: Plan) -> tuple[str, ...]:
    if plan.disassembly is not None:
        return plan.disassembly.removal_order
    return tuple(st.part for st in plan.steps)
