"""The figures drawn by a worker begun before the plan is made (``figure_worker``): the
bytes ``write_outputs`` draws itself, nothing drawn past the deadline, and no process
left behind."""

from __future__ import annotations

import time

import pytest
from conftest import TINY, write_stl_folder

from furniplan import deadline
from furniplan.io import PNG_ID_KEY
from furniplan.output import FIGURE_NAMES, FigureWorker, figure_makers
from furniplan.pipeline import sequence_path


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A tiny blueprint's sequence-only plan and its assembly."""
    blueprint = write_stl_folder(tmp_path_factory.mktemp("tiny") / "tiny", TINY)
    outcome = sequence_path(blueprint, units="mm")
    return outcome.plan, outcome.assembly


@pytest.mark.usefixtures("no_command_deadline")
def test_the_worker_draws_the_figures_write_outputs_draws(tiny):
    plan, assembly = tiny
    meta = {PNG_ID_KEY: "an id"}
    deadline.start(300.0)
    worker = FigureWorker(assembly)
    assert worker.send(plan, meta)
    drawn = worker.result()
    assert drawn == {name: make() for name, make in figure_makers(plan, assembly, meta)}
    assert set(drawn) == set(FIGURE_NAMES)


@pytest.mark.usefixtures("no_command_deadline")
def test_asked_for_it_the_worker_makes_the_page_write_outputs_makes(tiny):
    from furniplan.output import replay_html

    plan, assembly = tiny
    meta = {PNG_ID_KEY: "an id"}
    deadline.start(300.0)
    worker = FigureWorker(assembly)
    assert worker.send(plan, meta, page_id="an id")
    drawn = worker.result()
    assert drawn is not None and set(drawn) == {*FIGURE_NAMES, "plan.html"}
    assert drawn["plan.html"] == replay_html(plan, assembly, plan_id="an id").encode()


@pytest.mark.usefixtures("no_command_deadline")
def test_past_the_deadline_the_worker_draws_nothing(tiny):
    plan, assembly = tiny
    deadline.start(0.5)
    worker = FigureWorker(assembly)
    time.sleep(0.6)
    assert worker.send(plan, {})
    assert worker.result() == dict.fromkeys(FIGURE_NAMES)


@pytest.mark.usefixtures("no_command_deadline")
def test_a_worker_not_wanted_ends_and_none_starts_without_a_deadline(tiny):
    _, assembly = tiny
    deadline.start(300.0)
    worker = FigureWorker(assembly)
    child = worker._child
    worker.close()
    assert child is not None and not child.is_alive()
    deadline.stop()
    assert not FigureWorker(assembly).send(tiny[0], {})  # the caller draws them itself
