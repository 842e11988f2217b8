"""The replay page in a real browser: headless Chromium driven by Selenium.

Needs Debian's ``chromium`` and ``chromium-driver`` packages and the ``selenium``
Python package; skips (saying which is missing) without them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from browser_check import find_browser, look_at_page
from test_output import hand_arm_plan

from furniplan.output.html import write_html
from furniplan.pipeline import plan_path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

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
    table = plan_path(EXAMPLES / "table", units="mm", arms=False)
    box = plan_path(EXAMPLES / "box", units="mm", arms=False)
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
    planned = plan_path(folder, units="mm", arms=False)
    page = write_html(planned.plan, planned.assembly, tmp_path / "plan.html")
    look = look_at_page(
        page, play_s=0.2, probe="[document.title, document.querySelectorAll('img').length]"
    )
    assert look.ready and look.errors == ()
    title, images = look.probe
    assert "pwned" not in title and images == 0
    assert any(HTML_NAME in entry for entry in look.steps), look.steps
