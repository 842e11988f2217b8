"""The jaw grasp search finds the same grasps as before it was made faster, on real
parts (``jaw_cases.py``; ``tests/data/jaw_grasps.npz`` was written by the search as
it stood before): the same grasps in the same order, the same widths and scores,
and where there is none the same reason."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from jaw_cases import IKEA, PARTS, SCENES, TOOLS, key, searches

BEFORE = Path(__file__).resolve().parents[1] / "data" / "jaw_grasps.npz"
pytestmark = pytest.mark.skipif(not IKEA.is_dir(), reason=f"{IKEA} is absent")


@pytest.mark.parametrize(("model", "name"), PARTS)
def test_the_same_grasps_as_before(model: str, name: str) -> None:
    with np.load(BEFORE) as before:
        for tool in TOOLS:
            now = searches(model, name, tool)
            for scene in SCENES:
                where = f"{key(model, name, tool)}/{scene}"
                for field in ("T", "width", "score", "why", "proven"):
                    old, new = before[f"{where}/{field}"], now[f"{scene}/{field}"]
                    assert old.shape == new.shape, f"{where}: {field} {old.shape} {new.shape}"
                    assert np.array_equal(old, new), f"{where}: {field} differs"
