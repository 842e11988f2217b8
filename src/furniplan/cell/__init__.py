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
