"""Batch planning: many assemblies in local worker processes or on a Ray cluster.

``run_batch(paths, out_dir, runner, settings=BatchSettings(...))`` with a
``LocalRunner(workers)`` or ``RayRunner(address)``; ``furniplan batch`` is the
command (``furniplan/cli/batch.py``).
"""

from __future__ import annotations

from furniplan.batch.discover import Job, find_assemblies, make_jobs
from furniplan.batch.local import LocalRunner
from furniplan.batch.ray_runner import RayRunner
from furniplan.batch.run import BatchReport, BatchSettings, run_batch
from furniplan.batch.summary import CSV_FIELDS, read_csv, write_csv
from furniplan.batch.task import STATUSES, Result, Task, run_task

__all__ = [
    "CSV_FIELDS",
    "STATUSES",
    "BatchReport",
    "BatchSettings",
    "Job",
    "LocalRunner",
    "RayRunner",
    "Result",
    "Task",
    "find_assemblies",
    "make_jobs",
    "read_csv",
    "run_batch",
    "run_task",
    "write_csv",
]


# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "is_done": "furniplan.batch.store",
    "save": "furniplan.batch.store",
    "PHASE_FIELDS": "furniplan.batch.summary",
    "print_summary": "furniplan.batch.summary",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ += sorted(_LAZY)
