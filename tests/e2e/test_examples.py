"""The shipped examples, end to end: both arms plan each one, and the plan passes
the independent checker, the JSON schema and MuJoCo's replay (physics with the
parts fastened as placed, the paper's assumption). The table is planned by
``furniplan demo``, as a newcomer runs it, and read back from its files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.check import check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.geometry import Assembly
from furniplan.io import plan_from_dict, plan_to_dict, read_plan
from furniplan.io.plan_schema import plan_schema
from furniplan.pipeline import plan_path
from furniplan.plan import Plan
from furniplan.robot import default_workcell
from furniplan.sim import validate_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# The table is planned through `furniplan demo`, as a newcomer would run it.
NAMES = ("box", "table", "bookshelf")


@dataclass(frozen=True)
class Example:
    assembly: Assembly
    plan: Plan


@pytest.fixture(scope="module", params=NAMES)
def example(request, tmp_path_factory):
    name = request.param
    if name != "table":
        # A time limit no loaded machine reaches: the test checks plans, not speed.
        config = PlanConfig(seed=0, timeout_s=1800.0)
        outcome = plan_path(EXAMPLES / name, units="mm", config=config)
        return Example(outcome.assembly, outcome.plan)
    out = tmp_path_factory.mktemp("demo")
    demo = subprocess.run(
        [sys.executable, "-m", "furniplan.cli", "demo", "--out", str(out)],
        capture_output=True, text=True, timeout=1800, env={**os.environ, "COLUMNS": "200"},
    )  # fmt: skip
    assert demo.returncode == 0, demo.stdout + demo.stderr
    assert "MuJoCo validation: OK" in demo.stdout
    page = out / "plan.html"
    assert f"open {page.absolute()}" in demo.stdout.replace("\n", "")
    assert 0 < page.stat().st_size < 20e6
    assert {f.name for f in out.iterdir()} == {
        "plan.json", "plan.html", "exploded.png", "storyboard.png", ".furniplan-outputs"
    }  # fmt: skip
    return Example(load_assembly(EXAMPLES / name, units="mm"), read_plan(out / "plan.json"))


def test_every_part_is_placed_in_order_by_two_arms(example):
    plan = example.plan
    assert plan.status == "planned"
    assert [s.part for s in plan.steps] == list(plan.disassembly.assembly_order)
    # Both arms work: one places while the other holds a part placed before, on every
    # step after the first (or the step says why it needs no holder).
    assert {s.arm for s in plan.steps} | {s.hold_arm for s in plan.steps[1:]} == {"A", "B"}
    for step in plan.steps[1:]:
        assert step.hold_arm != step.arm
        assert step.held_part in [s.part for s in plan.steps[: step.index]] or step.unheld


def test_plan_passes_the_independent_checker(example):
    plan = example.plan
    tool = default_workcell().tool
    result = check_two_arm_plan(
        plan,
        example.assembly,
        tool_length_m=tool.length_m,
        cup_diameter_m=tool.cup_diameter_m,
    )
    assert result.ok, result.problems


def test_plan_json_is_valid_and_round_trips(example):
    data = json.loads(json.dumps(plan_to_dict(example.plan, example.assembly)))
    jsonschema.validate(data, plan_schema())
    assert plan_to_dict(plan_from_dict(data), example.assembly) == data


def test_plan_replays_clean_in_mujoco(example):
    report = validate_plan(example.plan, example.assembly, physics=True, fastened=True)
    assert report.ok, report.summary()
    assert report.samples > 1000


@pytest.mark.parametrize("example", ["box"], indirect=True)
def test_the_box_needs_a_regrasp_and_it_is_checked(example):
    # The box's holding arm stands in a side panel's way and moves its grip to a
    # placed part: a grip on a part that is already home. The checks above
    # (checker, MuJoCo) replay that grip from where the cup meets the part.
    placed: set[str] = set()
    regrips = []
    for event in example.plan.events:
        if event.kind == "grip" and event.part in placed:
            regrips.append(event)
        if event.kind == "hold":
            placed.add(event.part)
    assert regrips
    assert example.plan.stats["regrasps"] == len(regrips)


def test_no_carry_turns_a_joint_the_long_way_round(example):
    """A joint turning more than a full circle reaches each pose twice: where the
    carry's end lies more than half a turn from its start on such a joint, the
    lines in and the insert after it, all turned by a whole turn, would leave the
    joint's limits (else the carry would swing the part the long way round)."""
    wc = default_workcell()
    for arm in ("A", "B"):
        lower, upper = wc.model_of(arm).lower_rad, wc.model_of(arm).upper_rad
        segments = list(example.plan.segments(arm))
        for k, seg in enumerate(segments):
            if seg.kind != "carry" or segments[k - 1].kind != "lift":
                continue
            rest = [seg.q[-1:]]
            for later in segments[k + 1 :]:
                rest.append(later.q)
                if later.kind == "insert":
                    break
            q_after = np.vstack(rest)
            turn = 2.0 * np.pi * np.round((seg.q[0] - seg.q[-1]) / (2.0 * np.pi))
            for j in np.flatnonzero(turn):
                turned = q_after[:, j] + turn[j]
                assert (turned < lower[j] - 1e-9).any() or (turned > upper[j] + 1e-9).any(), (
                    f"arm {arm}'s carry at {seg.times[0]:.2f} s turns joint {j + 1} by "
                    f"{seg.q[-1, j] - seg.q[0, j]:+.2f} rad"
                )
