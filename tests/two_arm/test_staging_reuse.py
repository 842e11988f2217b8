"""Staging for the arms, on the table's real meshes in the UR10e cell (the bases on
the table's top): a staged part keeps clear of the arms at rest, and a part's spot,
which depends only on it and the parts staged before it, is found once however
the later parts' grasps change between attempts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.cell import load_cell
from furniplan.config import PlanConfig
from furniplan.geometry import analyse_contacts
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import (
    ArmMotion,
    GraspChoice,
    PlanCaches,
    Problem,
    clear_of_arms_at_rest,
    stage_for,
    workcell_for,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def table():
    assembly = load_assembly(EXAMPLES / "table", units="mm")
    config = PlanConfig(density_kg_m3=350.0)
    plan = plan_disassembly(assembly, config)
    contacts = analyse_contacts(assembly, config.tolerances)
    cell = workcell_for(config, cell=load_cell(EXAMPLES / "cells" / "ur10e-table.yaml"))
    motion = ArmMotion(Problem.build(assembly, contacts, plan, cell, config))
    grasps = GraspChoice(motion)
    order = motion.problem.order
    arms = {n: "AB"[k % 2] for k, n in enumerate(order)}
    return motion, grasps, arms


def test_a_part_standing_in_an_arm_at_rest_is_not_clear_and_staged_parts_are(table):
    motion, grasps, arms = table
    wc = motion.problem.workcell
    chosen = {n: grasps.usable(n, arms[n])[0] for n in arms}
    staged = stage_for(motion, PlanCaches(), arms, chosen)
    for name, T in staged.items():
        assert clear_of_arms_at_rest(motion, name, T), name
    # The same part with its centre where arm A's tool is at home: not clear.
    name = motion.problem.order[0]
    T = staged[name].copy()
    T[:3, 3] = motion.problem.kin["A"].tcp(wc.home("A"))[:3, 3]
    assert not clear_of_arms_at_rest(motion, name, T)


def test_a_part_s_spot_is_kept_while_later_grasps_change(table):
    motion, grasps, arms = table
    order = motion.problem.order
    last = order[-1]
    usable = grasps.usable(last, arms[last])
    assert len(usable) >= 2
    caches = PlanCaches()
    chosen = {n: grasps.usable(n, arms[n])[0] for n in order}
    first = stage_for(motion, caches, arms, chosen)
    assert len(caches.staged_parts) == len(order)
    again = stage_for(motion, caches, arms, {**chosen, last: usable[1]})
    # Only the last part, whose grasp changed, was staged anew; the others kept their
    # spots, as staging them again would have found.
    assert len(caches.staged_parts) == len(order) + 1
    for name in order[:-1]:
        np.testing.assert_array_equal(again[name], first[name])
    fresh = stage_for(motion, PlanCaches(), arms, {**chosen, last: usable[1]})
    for name in order:
        np.testing.assert_array_equal(again[name], fresh[name])


def test_grasp_tests_among_parts_are_answered_once_for_every_order(table):
    motion, _, arms = table
    problem = motion.problem
    memo: dict[bytes, bool] = {}
    usable = {n: GraspChoice(motion, memo).usable(n, arms[n]) for n in problem.order}
    asked = len(memo)
    assert asked > 0
    # Another order's planning rebuilds the problem (its shapes, its arm models): the
    # same questions find their answers kept, and the same grasps come out.
    again = ArmMotion(Problem.build(problem.assembly, problem.contacts, problem.sequence,
                                    problem.workcell, problem.config))  # fmt: skip
    shared = GraspChoice(again, memo)
    fresh = GraspChoice(again)
    for n in problem.order:
        kept = [g.T_part_tcp.tobytes() for g in shared.usable(n, arms[n])]
        assert kept == [g.T_part_tcp.tobytes() for g in usable[n]]
        assert kept == [g.T_part_tcp.tobytes() for g in fresh.usable(n, arms[n])]
    assert len(memo) == asked
