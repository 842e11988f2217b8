"""The robot cell from a cell file (``--cell FILE``, YAML or JSON): each arm's model,
base, pedestal, payload, joint limits and tools; the work surface; where parts may
wait; the fixed obstacles. ``docs/robot-cell.md`` describes the file, and
``furniplan/data/cell.schema.json`` is its JSON Schema."""

from furniplan.cell.file import cell_from_dict, load_cell, read_cell_file
from furniplan.cell.record import plan_cell
from furniplan.robot.cell_record import CELL_FORMAT_VERSION, cell_to_dict

__all__ = [
    "CELL_FORMAT_VERSION",
    "cell_from_dict",
    "cell_to_dict",
    "load_cell",
    "plan_cell",
    "read_cell_file",
]


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "CellFileError": "furniplan.cell.file",
    "cell_schema": "furniplan.cell.file",
    "MAX_FACES": "furniplan.cell.mesh_obstacle",
    "candidate_cell": "furniplan.cell.suggest",
    "distance_outside": "furniplan.cell.suggest",
    "suggest_bases": "furniplan.cell.suggest",
    "targets_of": "furniplan.cell.suggest",
    "reach_cell": "furniplan.cell.work_reach",
    "reach_dict": "furniplan.cell.work_reach",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
