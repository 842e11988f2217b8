"""The replay samples as the clearance allows (``sim.advance``): a shipped plan still
validates, on far fewer samples than the fixed fine grid, and its corrupted copies
(an arm driven into a part, a part left 5 mm off, a joint over its limit) still fail
with the same faults; the slow case checks them against the fixed grid itself."""

from __future__ import annotations

import lzma
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from furniplan.geometry import Assembly
from furniplan.io import load_plan_and_assembly
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline
from furniplan.robot import ArmKinematics, VacuumTool, arm_model, tool_from_dict
from furniplan.sim import ValidationReport, fine_steps, motion_reach_m, ur_geometry, validate_plan

REPO = Path(__file__).resolve().parents[2]
SHIPPED_PLAN = REPO / "tests" / "data" / "box_on_its_side_plan_2.0.json.xz"


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> tuple[Plan, Assembly]:
    path = tmp_path_factory.mktemp("shipped") / "plan.json"
    path.write_bytes(lzma.decompress(SHIPPED_PLAN.read_bytes()))
    return load_plan_and_assembly(path, REPO / "examples" / "box")


def arm_into_part(plan: Plan) -> Plan:
    """Step 2's approach ends with the cup 30 mm past the face it comes to."""
    st = plan.steps[2]
    rec = plan.tools.get(st.arm)
    tool = tool_from_dict(rec) if rec else VacuumTool()
    kin = ArmKinematics(arm_model(plan.arm_model), plan.T_world_base[st.arm], tool.T_flange_tcp)
    segs = list(st.segments)
    k = next(i for i, s in enumerate(segs) if s.kind == "approach" and s.arm == st.arm)
    T = kin.tcp(segs[k].q[-1])
    T[:3, 3] += 0.03 * T[:3, 2]
    q = segs[k].q.copy()
    q[-1] = kin.ik_closest(T, segs[k].q[-1])
    segs[k] = replace(segs[k], q=q)
    steps = list(plan.steps)
    steps[2] = replace(st, segments=tuple(segs))
    return replace(plan, steps=tuple(steps))


def part_off(plan: Plan) -> Plan:
    """Step 3's grasp recorded 5 mm along the tool from where the part is."""
    g = plan.steps[3].grasp
    T = g.T_part_tcp.copy()
    T[:3, 3] += 0.005 * T[:3, 2]
    steps = list(plan.steps)
    steps[3] = replace(steps[3], grasp=replace(g, T_part_tcp=T))
    return replace(plan, steps=tuple(steps))


def wrist_over_limit(plan: Plan) -> Plan:
    """Arm A's wrist 3 a full turn round everywhere: the same poses, past ±2π where
    it turned the other way."""
    qs = [q for st in plan.steps for s in st.segments if s.arm == "A" for q in s.q[:, 5]]
    turn = 2 * np.pi if max(qs) > 0 else -2 * np.pi
    steps = []
    for st in plan.steps:
        segs = []
        for s in st.segments:
            q = s.q.copy()
            if s.arm == "A":
                q[:, 5] += turn
            segs.append(replace(s, q=q))
        steps.append(replace(st, segments=tuple(segs)))
    return replace(plan, steps=tuple(steps))


def faults(report: ValidationReport) -> tuple:
    """What a report accuses, without depths, instants or sample counts."""
    return (
        report.ok,
        sorted({(c.body_a, c.body_b, c.step) for c in report.collisions}),
        sorted({(p.part, p.kind) for p in report.pose_errors if not p.ok}),
        sorted({(v.arm, v.joint, v.kind) for v in report.limit_violations}),
    )


def grid_samples(plan: Plan, assembly: Assembly) -> int:
    """How many samples the fixed fine grid takes (``replay``'s default steps)."""
    tl = PlanTimeline(plan)
    bps = tl.breakpoints()
    assert plan.disassembly is not None
    moved = assembly.transformed(plan.disassembly.T_world_assembly)
    step = min([5e-3] + [0.5 * p.thickness_m for p in moved.parts])
    geo = ur_geometry(plan.arm_model, plan.tool_length_m, plan.cup_diameter_m, plan.tools)
    fine = fine_steps(tl, bps, 0.01, step, motion_reach_m(geo, list(moved.parts)))
    return int(np.rint(np.diff(bps) / fine).sum()) + 1


def test_the_shipped_plan_validates_on_few_samples(shipped) -> None:
    plan, asm = shipped
    report = validate_plan(plan, asm)
    assert report.ok, report.summary()
    assert report.samples < grid_samples(plan, asm) / 4, report.summary()


def test_an_arm_driven_into_a_part_is_caught(shipped) -> None:
    plan, asm = shipped
    report = validate_plan(arm_into_part(plan), asm)
    st = plan.steps[2]
    assert not report.ok
    pairs = {(c.body_a, c.body_b) for c in report.collisions}
    assert (f"arm {st.arm} tool", f"part {st.part!r}") in pairs, report.summary()


def test_a_part_left_5_mm_off_is_caught(shipped) -> None:
    plan, asm = shipped
    report = validate_plan(part_off(plan), asm)
    assert not report.ok, report.summary()
    off = [p for p in report.pose_errors if not p.ok]
    assert off and all(p.part == plan.steps[3].part and 4.0 < p.position_mm < 6.0 for p in off)


def test_a_joint_over_its_limit_is_caught(shipped) -> None:
    plan, asm = shipped
    report = validate_plan(wrist_over_limit(plan), asm)
    assert not report.ok and not report.collisions, report.summary()
    kinds = {(v.arm, v.joint, v.kind) for v in report.limit_violations}
    assert kinds == {("A", 6, "position")}, report.summary()


@pytest.mark.slow
@pytest.mark.parametrize("corrupt", [None, arm_into_part, part_off, wrist_over_limit])
def test_the_faults_are_those_of_the_fixed_grid(shipped, corrupt) -> None:  # noqa: ANN001
    plan, asm = shipped
    plan = plan if corrupt is None else corrupt(plan)
    adaptive = validate_plan(plan, asm)
    fixed = validate_plan(plan, asm, fixed_grid=True)
    assert faults(adaptive) == faults(fixed), (adaptive.summary(), fixed.summary())
    assert adaptive.samples < fixed.samples
