"""Real furniture (../shared/data): every model planned and independently checked, or refused
for a specific reason; and the reach report refuses furniture too big for the UR5 cell.

Each model's expected outcome at the sequence level is in ``SEQUENCE_OUTCOME`` (measured);
a model not listed there (other data) must be planned or refused for a specific reason.
Which tests are marked slow is measured too: their sequence search takes over ~20 s.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import write_stl_folder

from furniplan.blueprint import load_assembly
from furniplan.check import check_disassembly
from furniplan.config import PlanConfig
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry import analyse_contacts
from furniplan.robot import default_workcell
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import check_part_distance

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
IKEA = DATA / "ikea-dev"
BEAM = DATA / "asap-beam"
MODELS = sorted(p.name for p in IKEA.iterdir() if p.is_dir()) if IKEA.is_dir() else []
# Measured with bench/real.py: no plan as-is, so every resting pose is searched too.
SLOW = {"box_lekman_0858", "desk_fredrik_0430", "table_lack_0825"}
SEQUENCE_TIMEOUT_S = 240.0
# With both arms and the default tools (`--tool auto`), as docs/real-furniture.md
# measured: "not proven" is a search cut by a budget (Lekman's removals; the desk's
# rail, which only a fixture would hold still for the jaws, a finite sample of grasps).
ARMS_OUTCOME = {m: "planned" for m in MODELS} | {
    "box_lekman_0858": "not proven",
    "desk_fredrik_0430": "not proven",
}
# "planned", or "not proven": the search ends for a budget or the time, never a proof.
SEQUENCE_OUTCOME = {m: "planned" for m in MODELS} | {"box_lekman_0858": "not proven"}


def _params():
    if not MODELS:
        return [pytest.param("<absent>", marks=pytest.mark.skip(reason=f"{IKEA} is absent"))]
    return [pytest.param(m, marks=[pytest.mark.slow] if m in SLOW else []) for m in MODELS]


def plan_or_refusal(assembly, expected: str = "planned"):
    """The sequence plan (as-is, then auto), or the last refusal: NoPlanPossible (proven)
    or BudgetExhausted (some removal cut by a sampling budget: not proven); a timeout
    only where the outcome expected is "not proven"."""
    contacts = analyse_contacts(assembly)
    refusal = None
    for orientation in ("as-is", "auto"):
        config = PlanConfig(orientation=orientation, timeout_s=SEQUENCE_TIMEOUT_S)
        try:
            return plan_disassembly(assembly, config, contacts=contacts), None
        except (NoPlanPossible, BudgetExhausted) as err:
            refusal = err
        except PlanningTimeout as err:
            if expected != "not proven":
                pytest.fail(f"{assembly.name}: sequence planning timed out, not refused: {err}")
            refusal = err
    return None, refusal


def assert_specific_refusal(err: NoPlanPossible | BudgetExhausted, names: tuple[str, ...]) -> None:
    """A refusal names the parts that cannot leave and, for each, what blocks it; one
    not proven says so."""
    if isinstance(err, BudgetExhausted):
        text = str(err)
        assert "not proven impossible" in text and any(n in text for n in names), text
        return
    assert "no disassembly found" in err.reason or "connected" in err.reason, err.reason
    assert any(n in err.reason for n in names), err.reason
    assert err.details, "a refusal must explain each stuck part"
    for line in err.details:
        stuck = line.split(":")[0].strip()
        assert stuck in names, line
        blockers = re.findall(r"blocked by ([^)]*)\)", line)
        assert blockers, line
        assert all(b.strip() in names for b in blockers[0].split(",")), line


def assert_reach_report(assembly, plan) -> None:
    """Either every part is within reach, or the message gives the distance and the reach."""
    seen = assembly.transformed(plan.T_world_assembly)
    try:
        check_part_distance(seen, plan, default_workcell())
    except NoPlanPossible as err:
        assert (
            re.search(
                r"nearest point is \d+\.\d\d m from arm \w+'s shoulder, beyond the \d+\.\d\d m",
                err.reason,
            )
            or "covers the base of arm" in err.reason
        ), err.reason


@pytest.mark.parametrize("model", _params())
def test_ikea_model_planned_or_refused(model):
    assembly = load_assembly(IKEA / model, units="m")
    expected = SEQUENCE_OUTCOME.get(model)
    plan, refusal = plan_or_refusal(assembly, expected or "planned")
    if expected == "not proven":
        assert plan is None and not isinstance(refusal, NoPlanPossible), refusal
        assert "not proven impossible" in str(refusal), refusal
        return
    if plan is None:
        assert expected is None, f"{model}: expected a plan, got: {refusal}"
        assert refusal is not None
        assert_specific_refusal(refusal, assembly.names)
        return
    assert check_disassembly(assembly, plan) == []
    assert sorted(plan.assembly_order) == sorted(assembly.names)
    assert_reach_report(assembly, plan)


def test_asap_beam_planned_or_refused():
    if not BEAM.is_dir():
        pytest.skip(f"{BEAM} is absent")
    assembly = load_assembly(BEAM, units="cm")
    plan, refusal = plan_or_refusal(assembly)
    assert plan is not None, f"the beam: expected a plan, got: {refusal}"
    assert check_disassembly(assembly, plan) == []
    assert_reach_report(assembly, plan)


def _scaled_table(tmp_path: Path, factor: float):
    table = load_assembly(REPO / "examples" / "table", units="mm")
    folder = tmp_path / f"table_x{factor:g}"
    folder.mkdir()
    for part in table.parts:
        part.world_mesh.apply_scale(factor).export(folder / f"{part.name}.stl")
    return load_assembly(folder, units="m")


def test_three_times_scaled_table_is_refused_with_reach_numbers(tmp_path):
    """Refused by the reach report, before any arm motion or staging, with the numbers:
    a 1.35 m table stands over both arms' bases."""
    from furniplan.two_arm import plan_two_arm_assembly

    big = _scaled_table(tmp_path, 3.0)
    plan = plan_disassembly(big, PlanConfig())
    workcell = default_workcell()
    with pytest.raises(NoPlanPossible) as caught:
        plan_two_arm_assembly(big, plan, workcell, PlanConfig())
    reason = caught.value.reason
    match = re.search(r"out of reach.*\(([\d.]+) × ([\d.]+) m.*covers the base of arm 'A'", reason)
    assert match, reason
    assert float(match.group(1)) == pytest.approx(3 * 0.45, abs=0.01)


def test_out_of_reach_part_is_named_with_the_distance(tmp_path):
    """A block on a 1.4 m post: beyond every arm's TCP reach."""
    from furniplan.two_arm import plan_two_arm_assembly

    folder = write_stl_folder(
        tmp_path / "post",
        {
            "plate": ((0.20, 0.20, 0.02), (0.0, 0.0, 0.01)),
            "post": ((0.04, 0.04, 1.40), (0.0, 0.0, 0.72)),
            "block": ((0.20, 0.20, 0.05), (0.0, 0.0, 1.445)),
        },
    )
    assembly = load_assembly(folder, units="m")
    plan = plan_disassembly(assembly, PlanConfig())
    workcell = default_workcell()
    with pytest.raises(NoPlanPossible) as caught:
        plan_two_arm_assembly(assembly, plan, workcell, PlanConfig())
    match = re.search(r"part '([^']+)' .*out of reach.*?(\d+\.\d\d) m.*?(\d+\.\d\d) m",
                      caught.value.reason)  # fmt: skip
    assert match, caught.value.reason
    assert match.group(1) == "block"
    assert float(match.group(2)) > float(match.group(3))


def test_table_at_its_own_size_passes_the_distance_check(tmp_path):
    table = _scaled_table(tmp_path, 1.0)
    check_part_distance(table, plan_disassembly(table, PlanConfig()), default_workcell())


@pytest.mark.slow
@pytest.mark.parametrize("model", _params())
def test_ikea_model_planned_with_both_arms_or_refused(model):
    """The whole pipeline as `furniplan plan --orientation auto` runs it: a plan that
    the independent checker and MuJoCo pass, or a refusal that names a part and
    gives a number."""
    from furniplan.check import check_two_arm_plan
    from furniplan.pipeline import plan_path
    from furniplan.sim import validate_plan

    config = PlanConfig(orientation="auto", timeout_s=600.0)
    expected = ARMS_OUTCOME.get(model)
    try:
        outcome = plan_path(IKEA / model, units="m", config=config)
    except (NoPlanPossible, BudgetExhausted) as err:
        # Proven, or cut by a sampling budget (then it says not proven).
        text = str(err)
        assert isinstance(err, NoPlanPossible) or "not proven impossible" in text, text
        got = "proven" if isinstance(err, NoPlanPossible) else "not proven"
        assert expected in (None, got), f"{model}: expected {expected}, got: {text}"
        names = load_assembly(IKEA / model, units="m").names
        assert any(repr(n) in text or f" {n}" in text for n in names), text
        assert re.search(r"\d", text), text
        return
    assert expected in (None, "planned"), f"{model}: expected {expected}, got a plan"
    plan = outcome.plan
    seen = outcome.assembly  # as loaded: the checkers apply the plan's frame
    tool = default_workcell().tool
    result = check_two_arm_plan(
        plan, seen, tool_length_m=tool.length_m, cup_diameter_m=tool.cup_diameter_m
    )
    assert result.ok, result.problems
    assert validate_plan(plan, seen).ok


DOCKSTRA = IKEA / "table_dockstra_0279"
AGNE = IKEA / "chair_agne_0010"


def planned_and_checked(folder: Path, config: PlanConfig):
    """The plan of the model in ``folder``, passed by the independent checker and MuJoCo."""
    from furniplan.check import check_two_arm_plan
    from furniplan.pipeline import plan_path
    from furniplan.sim import validate_plan

    outcome = plan_path(folder, units="m", config=config)
    plan = outcome.plan
    assert plan.status == "planned"
    result = check_two_arm_plan(plan, outcome.assembly)
    assert result.ok, result.problems
    report = validate_plan(plan, outcome.assembly)
    assert report.ok, report.summary()
    return plan


@pytest.mark.skipif(not DOCKSTRA.is_dir(), reason=f"{DOCKSTRA} is absent")
def test_the_round_legged_table_is_planned_by_a_cup_arm_and_a_jaw_arm():
    """Its leg, a 16-sided tube tapering 1.9° a side, is held by the 2F-85's pads
    (each tilted half the taper), its ring plates by a 20 mm cup: the plan passes the
    independent checker and MuJoCo."""
    config = PlanConfig(
        tools=(("A", "suction"), ("B", "2f85")), cup_diameter_m=0.02, timeout_s=600.0
    )
    plan = planned_and_checked(DOCKSTRA, config)
    assert [s.arm for s in plan.steps if s.part == "1_part1"] == ["B"]


@pytest.mark.slow
@pytest.mark.skipif(not AGNE.is_dir(), reason=f"{AGNE} is absent")
def test_the_bent_rod_chair_is_planned_by_two_jaw_arms_its_frames_waiting_in_racks():
    """Its leg frames stand only on their rod ends, where the bare floor lets them fall
    at 1.4°: each waits between the two walls of a staging rack, which the arms' motions
    keep clear of; the plan passes the independent checker and MuJoCo."""
    config = PlanConfig(tools=(("A", "2f85"), ("B", "2f85")), timeout_s=600.0)
    plan = planned_and_checked(AGNE, config)
    frames = [s for s in plan.steps if s.part in ("2_part2", "3_part3")]
    assert len(frames) == 2
    for step in frames:
        assert step.staged_tip_deg is not None and step.staged_tip_deg < 2.0
        assert len(step.rack) == 2
