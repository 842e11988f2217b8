"""Shared fixtures: the external data folder, and folders of box-shaped STL parts."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import pytest
import trimesh

# <repo>/../shared/data, read in place; tests using it skip when it is absent.
SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"

Box = tuple[Sequence[float], Sequence[float]]  # (extents, centre), in the file's units

# Two boxes, one on the other, in millimetres: plans in well under a second without arms.
TINY = {"base": ((200, 200, 20), (0, 0, 10)), "block": ((100, 100, 50), (0, 0, 45))}


def run_command(argv: list[str]) -> int:
    """The ``furniplan`` command in this process; argparse's exits become return codes."""
    from furniplan.cli import main

    try:
        return main(argv)
    except SystemExit as e:
        return int(e.code or 0)


@pytest.fixture
def no_command_deadline():
    """The deadline a command in this process starts is stopped after the test."""
    from furniplan import deadline

    yield
    deadline.stop()


@pytest.fixture
def shared_data() -> Path:
    """The shared data folder (ikea-dev/, asap-beam/, ...); skips when absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared data folder {SHARED_DATA} is absent")
    return SHARED_DATA


def box_mesh(extents: Sequence[float], centre: Sequence[float]) -> trimesh.Trimesh:
    """An axis-aligned box of ``extents`` centred at ``centre``."""
    return trimesh.creation.box(extents=extents).apply_translation(centre)


def write_stl_folder(folder: Path, boxes: Mapping[str, Box], ascii: bool = False) -> Path:
    """Write one STL file ``<name>.stl`` per box into ``folder`` (created); returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, (extents, centre) in boxes.items():
        box_mesh(extents, centre).export(
            folder / f"{name}.stl", file_type="stl_ascii" if ascii else "stl"
        )
    return folder


@pytest.fixture
def tmp_stl_folder(tmp_path: Path) -> Callable[..., Path]:
    """``make(boxes, ascii=False, name="blueprint")``: a folder of box STLs under tmp_path."""

    def make(boxes: Mapping[str, Box], ascii: bool = False, name: str = "blueprint") -> Path:
        return write_stl_folder(tmp_path / name, boxes, ascii=ascii)

    return make
