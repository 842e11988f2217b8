"""Parts that hold each other so that none can start to move: the search's refusal says
more time will not help, and names the overlaps the model has among them."""

from __future__ import annotations

from pathlib import Path

import pytest
from fixtures_geometry import assembly_from_meshes, box_between, difference

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig, Tolerances
from furniplan.errors import BudgetExhausted
from furniplan.geometry import CollisionWorld
from furniplan.sequence import Catch, plan_disassembly

LEKMAN = Path(__file__).resolve().parents[3] / "shared" / "data" / "ikea-dev" / "box_lekman_0858"
FAST = PlanConfig(orientation="as-is", timeout_s=60.0, rrt_time_s=0.2)


def panel_in_closed_frame():
    """A 10 mm panel lying in a groove that runs all round the inside of a one-piece
    frame (as a door panel sits in its rails): the panel's faces show through the
    frame's opening, so no cavity shuts it in, yet neither part can move."""
    frame = difference(
        box_between((-0.15, -0.15, 0.0), (0.15, 0.15, 0.04)),
        box_between((-0.10, -0.10, -0.01), (0.10, 0.10, 0.05)),
        box_between((-0.12, -0.12, 0.015), (0.12, 0.12, 0.025)),
    )
    panel = box_between((-0.12, -0.12, 0.015), (0.12, 0.12, 0.025))
    return assembly_from_meshes("framed", {"frame": frame, "panel": panel})


def panel_on_frame():
    """The same frame with the panel lying on top of it, free to lift."""
    frame = difference(
        box_between((-0.15, -0.15, 0.0), (0.15, 0.15, 0.04)),
        box_between((-0.10, -0.10, -0.01), (0.10, 0.10, 0.05)),
    )
    panel = box_between((-0.12, -0.12, 0.04), (0.12, 0.12, 0.05))
    return assembly_from_meshes("on_frame", {"frame": frame, "panel": panel})


def test_a_panel_in_the_grooves_of_a_closed_frame_is_caught_and_one_on_top_is_not():
    held = panel_in_closed_frame()
    catch = Catch(held, CollisionWorld(held, Tolerances()))
    assert catch.caught("panel", frozenset({"frame"})) is not None
    assert catch.caught("frame", frozenset({"panel"})) is not None
    free = panel_on_frame()
    catch = Catch(free, CollisionWorld(free, Tolerances()))
    assert catch.caught("panel", frozenset({"frame"})) is None


def test_an_interlocked_assembly_is_refused_saying_more_time_will_not_help():
    with pytest.raises(BudgetExhausted) as info:
        plan_disassembly(panel_in_closed_frame(), FAST)
    err = info.value
    text = str(err)
    assert text.startswith("no disassembly found, and more time will not find one"), text
    assert "the parts left (frame, panel) interlock" in text, text
    assert "before any point of it moves 5 mm" in text and "not proven" in text, text
    assert err.held and "in the full assembly" in err.held


def test_lekman_box_as_modelled_interlocks_and_its_overlaps_are_named():
    """The box's side 2_part2 has fingers buried in the solid corner of 3_part3 (the
    model's 6.3 mm overlap): once the lid is off, no part can start to move."""
    if not LEKMAN.is_dir():
        pytest.skip(f"{LEKMAN} is absent")
    with pytest.raises(BudgetExhausted) as info:
        plan_disassembly(load_assembly(LEKMAN, units="m"), PlanConfig(orientation="as-is"))
    held = info.value.held
    assert held.startswith("after removing 1_part1, the parts left (0_part0, 2_part2"), held
    assert "2_part2 and 3_part3 by 6.3 mm" in held, held
