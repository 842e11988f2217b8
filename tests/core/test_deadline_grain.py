"""The command's deadline is consulted inside the long loops (grasp sampling, staging,
placement) and its clock starts with the process: a passed deadline stops each loop
at its next step with ``PlanningTimeout`` naming what it had done, never a refusal."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
from test_staging import BASES, best_grasps, model_assembly

from furniplan import deadline
from furniplan.errors import PlanningTimeout
from furniplan.grasps.tool_grasps import tool_grasps
from furniplan.robot import make_tool
from furniplan.staging import StagingFloor, stage_parts


@pytest.fixture
def passed():
    """A command deadline that has already passed (forgotten afterwards)."""
    deadline.start(1.0, started_at=time.monotonic() - 2.0)
    yield
    deadline.stop()


@pytest.fixture(scope="module")
def box():
    return model_assembly("box")


@pytest.mark.parametrize("tool", ["suction", "2f85"])
def test_grasp_sampling_stops_at_a_passed_deadline(box, passed, tool):
    part = box.parts[0]
    with pytest.raises(PlanningTimeout, match=rf"grasps of {part.name!r}"):
        tool_grasps(make_tool(tool), part, box)


def test_staging_stops_at_a_passed_deadline(box):
    grasps = best_grasps(box)  # before the deadline passes
    order = [n for n in box.names if n in grasps]
    arms = {n: "AB"[i % 2] for i, n in enumerate(order)}
    deadline.start(1.0, started_at=time.monotonic() - 2.0)
    try:
        with pytest.raises(PlanningTimeout, match=r"0 of \d+ parts staged"):
            stage_parts(box, order, arms, grasps, StagingFloor(BASES))
    finally:
        deadline.stop()


def test_without_a_deadline_the_loops_run_to_the_end(box):
    deadline.stop()
    assert tool_grasps(make_tool("suction"), box.parts[0], box)


def test_the_clock_starts_when_the_process_did():
    code = (
        "import time; time.sleep(0.5)\n"
        "from furniplan import deadline\n"
        "print(time.monotonic() - deadline.process_start())\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    age = float(r.stdout)
    assert 0.45 <= age < 30.0  # the sleep before the import counts; /proc ticks are 10 ms


def test_a_deadline_started_in_the_past_is_shorter():
    d = deadline.start(10.0, started_at=time.monotonic() - 4.0)
    try:
        assert d is not None and 5.0 < d.left_s() <= 6.0
    finally:
        deadline.stop()


def test_a_segment_check_stops_between_batches_when_told():
    import numpy as np

    from furniplan.motion import segment_free

    seen: list[int] = []

    def valid(q) -> bool:
        seen.append(1)
        return bool(q[0] < 0.9)

    a, b = np.zeros(6), np.r_[1.0, np.zeros(5)]
    assert segment_free(valid, a, b, 0.01, stop=lambda: True) == (False, 0) and not seen
    # Never told to stop: the same answer and count as one batched check.
    assert segment_free(valid, a, b, 0.01, stop=lambda: False) == segment_free(valid, a, b, 0.01)
    assert segment_free(valid, a, 0.5 * b, 0.01, stop=lambda: False) == (True, 50)
