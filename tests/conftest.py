"""Shared fixtures: the external data folder, and folders of box-shaped STL parts."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import pytest
import trimesh

# <repo>/../shared/data, read in place; tests using it skip when it is absent.
SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"

Box = tuple[Sequence[float], Sequence[float]]  # (extents, centre), in the file's units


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
