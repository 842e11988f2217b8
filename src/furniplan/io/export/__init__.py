"""Export a plan to a robot cell: ``export_plan(plan, format, out_dir)``.

Formats (files per arm ``A`` and ``B``):

- ``csv``: ``arm_<arm>.csv``, the joints and tool state sampled at the rate;
- ``urscript``: ``arm_<arm>.script``, the program for that arm's controller;
- ``ros2``: ``arm_<arm>.ros2.yaml``, JointTrajectory per segment, tool events;
- ``mjcf``: ``scene.xml`` with ``meshes/``, and the CSVs to replay in it;
- ``urdf``: ``cell.urdf``, the cell (both arms, pedestals, surface, obstacles), with
  ``meshes/`` for its mesh obstacles.

Every file is written atomically; a failed export leaves none of its files.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from furniplan.errors import ConfigError
from furniplan.geometry.assembly import Assembly
from furniplan.io.export.cell import CellModel, load_cell, smallest_clearance
from furniplan.io.export.io_map import ArmIO, read_io
from furniplan.io.export.joint_csv import csv_text
from furniplan.io.export.payload import ArmPayloads
from furniplan.io.export.program import programs
from furniplan.io.export.sampler import check_rate, sample_arm
from furniplan.io.export.source import PlanSource, read_source, source_of
from furniplan.io.export.write import write_files
from furniplan.io.plan_json import plan_id
from furniplan.plan import Plan

FORMATS = ("urscript", "csv", "ros2", "mjcf", "urdf")
DEFAULT_RATE_HZ = 125.0  # the UR5's (CB-series) servo rate; 500 for e-Series
DEFAULT_PREFIXES = {"A": "a_", "B": "b_"}


@dataclass(frozen=True)
class ControllerSettings:
    """What an export needs to know of the arms' controllers.

    rate_hz: sample rate (125 Hz for a UR5, 500 Hz for an e-Series).
    io: the pins (an ``--io`` JSON file, or arm → ``ArmIO``); default: ``io_map``'s.
    prefixes: arm → ROS joint name prefix (default ``a_``, ``b_``; ros2, urdf).
    """

    rate_hz: float = DEFAULT_RATE_HZ
    io: str | Path | Mapping[str, ArmIO] | None = None
    prefixes: Mapping[str, str] | None = None

    def pins(self, arms: list[str]) -> dict[str, ArmIO]:
        """arm → its pins: read from ``io``'s file, as given, or the defaults."""
        if isinstance(self.io, str | Path):
            return read_io(Path(self.io), arms)
        return dict(self.io) if self.io is not None else read_io(None, arms)


def _csvs(source: PlanSource, rate_hz: float) -> dict[str, str | bytes]:
    arms = sorted(source.plan.T_world_base)
    return {f"arm_{arm}.csv": csv_text(sample_arm(source.plan, arm, rate_hz)) for arm in arms}


def _urdf(source: PlanSource, prefixes: Mapping[str, str] | None) -> dict[str, str | bytes]:
    from furniplan.cell import plan_cell
    from furniplan.io.export.urdf import cell_urdf, urdf_meshes

    cell = plan_cell(source.plan)
    if cell is None:
        raise ConfigError(
            f"plan {source.name!r} has no arms (planned with --no-arms): there is no cell "
            "to export; plan it with both arms"
        )
    names = {**DEFAULT_PREFIXES, **(prefixes or {})}
    arms = {a: names.get(a, f"{a.lower()}_") for a in cell.arm_names}
    return {"cell.urdf": cell_urdf(cell, arms, f"furniplan_{cell.name}"), **urdf_meshes(cell)}


def export_files(
    source: PlanSource,
    format: str,
    *,
    controllers: ControllerSettings = ControllerSettings(),
    blueprint: Path | None = None,
    assembly: Assembly | None = None,
) -> dict[str, str | bytes]:
    """relative path → content of the export, nothing written yet."""
    if format not in FORMATS:
        raise ConfigError(f"unknown export format {format!r}; formats are: {', '.join(FORMATS)}")
    rate_hz = check_rate(controllers.rate_hz)
    arms = sorted(source.plan.T_world_base)
    pins = controllers.pins(arms)
    if format == "csv":
        return _csvs(source, rate_hz)
    if format == "urdf":
        return _urdf(source, controllers.prefixes)
    if format == "mjcf":
        from furniplan.io.export.mjcf import mjcf_files

        return {
            **mjcf_files(source, load_cell(source, blueprint, assembly)),
            **_csvs(source, rate_hz),
        }
    progs, found = programs(source.plan, rate_hz)
    if format == "ros2":
        from furniplan.io.export.ros2 import ros2_document, ros2_text

        names = {**DEFAULT_PREFIXES, **(controllers.prefixes or {})}
        return {
            f"arm_{arm}.ros2.yaml": ros2_text(
                ros2_document(source, arm, names.get(arm, f"{arm.lower()}_"), pins[arm], found)
            )
            for arm in arms
        }
    from furniplan.io.export.urscript import urscript_program

    model = load_cell(source, blueprint, assembly)
    clearance = smallest_clearance(source, model, tuple(p.samples for p in progs))
    return {
        f"arm_{p.arm}.script": urscript_program(
            source, p, found, pins[p.arm], clearance, _payloads(source, model, p.arm)
        )
        for p in progs
    }


def _payloads(source: PlanSource, model: CellModel, arm: str) -> ArmPayloads:
    from furniplan.cell import plan_cell

    cell = plan_cell(source.plan)
    assert cell is not None  # a plan with arm steps has its arms' cell
    return ArmPayloads(source.plan, cell, model.assembly, arm)


def export_plan(
    plan: Plan | str | Path,
    format: str,
    out_dir: str | Path,
    *,
    controllers: ControllerSettings = ControllerSettings(),
    blueprint: str | Path | None = None,
    assembly: Assembly | None = None,
) -> tuple[Path, ...]:
    """Export ``plan`` (a plan.json path, or a ``Plan``) as ``format`` into ``out_dir``.

    controllers: the sample rate, I/O pins and ROS joint name prefixes (defaults:
    125 Hz, ``io_map``'s pins, ``a_`` and ``b_``).
    blueprint: the assembly's files when they moved since planning (urscript, mjcf).
    assembly: the assembly as loaded, for a ``Plan`` in memory (urscript, mjcf).
    Returns the files written. Bad input raises BlueprintError or ConfigError
    and leaves no file.
    """
    source = read_source(Path(plan)) if isinstance(plan, str | Path) else source_of(plan)
    # The pins file is read (and refused) before anything else is checked.
    controllers = replace(controllers, io=controllers.pins(sorted(source.plan.T_world_base)))
    files = export_files(
        source,
        format,
        controllers=controllers,
        blueprint=None if blueprint is None else Path(blueprint),
        assembly=assembly,
    )
    # The plan file's own id, so the export names the plan.json it came from.
    pid = source.raw.get("plan_id")
    return write_files(Path(out_dir), files, pid if isinstance(pid, str) else plan_id(source.plan))


__all__ = ["DEFAULT_RATE_HZ", "FORMATS", "ControllerSettings", "export_files", "export_plan"]
