"""Files furniplan writes and reads: plan.json (its JSON form, schema and checks), a
plan's files as one set, and exports for robot cells (``export/``)."""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "export_files": "furniplan.io.export",
    "export_plan": "furniplan.io.export",
    "UR_JOINTS": "furniplan.io.export.sampler",
    "PlanSource": "furniplan.io.export.source",
    "source_of": "furniplan.io.export.source",
    "origin_attrs": "furniplan.io.export.urdf",
    "collapse_rows": "furniplan.io.json_rows",
    "rows_json": "furniplan.io.json_rows",
    "MAX_LIST": "furniplan.io.plan_checks",
    "load_plan_and_assembly": "furniplan.io.plan_files",
    "plan_from_dict": "furniplan.io.plan_json",
    "plan_id": "furniplan.io.plan_json",
    "plan_id_of": "furniplan.io.plan_json",
    "plan_to_dict": "furniplan.io.plan_json",
    "read_plan": "furniplan.io.plan_json",
    "write_plan": "furniplan.io.plan_json",
    "OUTPUT_NAMES": "furniplan.io.plan_outputs",
    "PNG_ID_KEY": "furniplan.io.plan_outputs",
    "write_html": "furniplan.io.plan_outputs",
    "write_outputs": "furniplan.io.plan_outputs",
    "with_usable_locations": "furniplan.io.plan_paths",
    "validate_plan_json": "furniplan.io.plan_schema",
    "EVENTS_RENAMED": "furniplan.io.plan_versions",
    "UNRECORDED": "furniplan.io.plan_versions",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
