"""The replay page in a real browser: headless Chromium driven by Selenium.

Needs Debian's ``chromium`` and ``chromium-driver`` packages and the ``selenium``
Python package; skips (saying which is missing) without them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from browser_check import canvas_png, find_browser, look_at_page, open_page, severe_errors
from gripper_plans import frame_assembly, plan_with_tools
from test_output import hand_arm_plan

from furniplan.io import write_html
from furniplan.pipeline import Site, plan_path, sequence_path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

pytestmark = [
    pytest.mark.skipif(
        find_browser() is None,
        reason="chromium and chromedriver are not installed "
        "(apt-get install -y chromium chromium-driver)",
    ),
]


@pytest.fixture(scope="module", autouse=True)
def _selenium():
    pytest.importorskip("selenium", reason="the selenium package is not installed")


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    out = tmp_path_factory.mktemp("pages")
    table = sequence_path(EXAMPLES / "table", units="mm")
    box = sequence_path(EXAMPLES / "box", units="mm")
    arms = hand_arm_plan(box.assembly, box.plan.disassembly)
    return {
        "no-arms table": (write_html(table.plan, table.assembly, out / "table.html"), table.plan),
        "two-arm box": (write_html(arms, box.assembly, out / "box.html"), arms),
    }


@pytest.mark.parametrize("name", ["no-arms table", "two-arm box"])
def test_page_plays_in_chromium(pages, name):
    page, plan = pages[name]
    look = look_at_page(page, play_s=1.5, speed="4")
    assert look.ready, "the page never drew its first frame"
    assert look.errors == ()
    # The canvas shows a scene, not one flat colour.
    assert look.before.std() > 8.0
    assert len(np.unique(look.before.reshape(-1, 3), axis=0)) > 50
    # Playing moves things.
    change = np.abs(look.before.astype(int) - look.after.astype(int)).max(axis=2)
    assert (change > 30).mean() > 0.001
    assert len(look.steps) == len(plan.disassembly.assembly_order)
    for entry, part in zip(look.steps, plan.disassembly.assembly_order, strict=True):
        assert part in entry


# A part name made of HTML, as a file name can be: the page must show it as text.
HTML_NAME = "<img src=x onerror=\"document.title='pwned'\">"


def test_a_part_named_with_html_shows_as_text(tmp_path):
    from conftest import write_stl_folder

    folder = write_stl_folder(
        tmp_path / "bp",
        {"base": ((200, 200, 20), (0, 0, 10)), HTML_NAME: ((100, 100, 50), (0, 0, 45))},
    )
    planned = sequence_path(folder, units="mm")
    page = write_html(planned.plan, planned.assembly, tmp_path / "plan.html")
    look = look_at_page(
        page, play_s=0.2, probe="[document.title, document.querySelectorAll('img').length]"
    )
    assert look.ready and look.errors == ()
    title, images = look.probe
    assert "pwned" not in title and images == 0
    assert any(HTML_NAME in entry for entry in look.steps), look.steps


@pytest.fixture(scope="module")
def jaw_page(tmp_path_factory):
    """The frame planned with the cup on arm A and a 2F-85 on arm B, as a page."""
    asm = frame_assembly()
    plan = plan_with_tools(asm, "A=suction,B=2f85")
    assert plan.status == "planned" and plan.tools["B"]["name"] == "2f85"
    return write_html(plan, asm, tmp_path_factory.mktemp("jaws") / "frame.html"), plan


def test_page_draws_the_2f85_fingers_open_and_closed_on_the_rail(jaw_page):
    page, plan = jaw_page
    rail = next(s for s in plan.steps if s.part == "rail")
    assert rail.arm == "B"
    rec = plan.tools["B"]
    thickness, margin = float(rec["finger_thickness_m"]), float(rec["open_margin_m"])
    holding = next(g for g in plan.segments("B") if g.part == "rail")
    gripped = min(e.time_s for e in plan.events if e.arm == "B" and e.kind == "grip")
    moments = {
        "approaching": (0.5 * gripped, rail.grasp.width_m + 2 * margin),
        "holding": (0.5 * (holding.start_s + holding.end_s), rail.grasp.width_m),
    }
    with open_page(page) as driver:
        assert json.loads(driver.execute_script("return document.body.dataset.boxes")) == {
            "A": 0,
            "B": 5,
        }
        for when, (t, width) in moments.items():
            driver.execute_script(f"furniplan.setTime({t}); furniplan.render();")
            drawn = driver.execute_script("return furniplan.drawn()")
            assert drawn["A"] == [], "the cup arm has no boxes"
            boxes = {b["name"]: b for b in drawn["B"]}
            assert set(boxes) == {
                "tool_palm",
                "tool_finger_l",
                "tool_finger_r",
                "tool_pad_l",
                "tool_pad_r",
            }
            # The pads' centres stand a pad thickness further apart than their faces.
            gap = np.linalg.norm(
                np.subtract(boxes["tool_pad_l"]["centre"], boxes["tool_pad_r"]["centre"])
            )
            assert gap - thickness == pytest.approx(width, abs=2e-4), when
            # Look closely at the gripper: hiding the boxes changes the pixels where
            # the page says it drew them.
            palm = boxes["tool_palm"]["centre"]
            driver.execute_script(
                f"furniplan.cam.target = {palm}; furniplan.cam.dist = 0.5; furniplan.render();"
            )
            drawn = driver.execute_script("return furniplan.drawn()")
            shown = canvas_png(driver)
            driver.execute_script("furniplan.show.boxes = false; furniplan.render();")
            hidden = canvas_png(driver)
            driver.execute_script("furniplan.show.boxes = true; furniplan.render();")
            changed = np.abs(shown.astype(int) - hidden.astype(int)).max(axis=2) > 30
            assert changed.mean() > 0.002, when
            seen = []
            for b in drawn["B"]:
                x, y = (int(round(v)) for v in b["pixel"])
                seen.append(bool(changed[max(y - 3, 0) : y + 4, max(x - 3, 0) : x + 4].any()))
            assert sum(seen) >= 3, (when, seen)
        text = driver.execute_script("return document.getElementById('msg').textContent")
        assert "close jaws on rail" in text, text
        assert severe_errors(driver) == ()


def test_page_of_a_tool_change_lists_it_and_plays(tmp_path):
    """The changer cell's stack (``test_tool_changes``): the page draws arm A with the
    tool on it at each time, and lists the change under its step."""
    from conftest import write_stl_folder
    from test_tool_changes import CELL, STACK

    from furniplan.cell import load_cell

    folder = write_stl_folder(tmp_path / "stack", STACK)
    outcome = plan_path(folder, units="mm", site=Site(load_cell(CELL)))
    page = write_html(outcome.plan, outcome.assembly, tmp_path / "stack.html")
    look = look_at_page(page, play_s=1.5, speed="4")
    assert look.ready and look.errors == ()
    assert look.steps[2].endswith("arm A: change tool suction:30 → 2f85 (for rod)")
