"""The phase clock: nested phases count exclusively and the split adds up to the wall
time. A fake clock stands in for ``time.monotonic``, so nothing here depends on speed."""

from __future__ import annotations

import pytest

from furniplan import phase_clock
from furniplan.phase_clock import OTHER, PHASES, PhaseSplit


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> FakeClock:
    fake = FakeClock()
    monkeypatch.setattr(phase_clock.time, "monotonic", fake)
    phase_clock.start()
    return fake


def test_nested_phases_count_exclusively_and_add_up(clock: FakeClock) -> None:
    clock.advance(1.0)  # before any phase: other
    with phase_clock.timed("arms"):
        clock.advance(2.0)
        with phase_clock.timed("grasps"):
            clock.advance(3.0)
            with phase_clock.timed("arms"):  # the same phase again, deeper
                clock.advance(0.5)
        clock.advance(4.0)
    split = phase_clock.split()
    assert split.wall_s == pytest.approx(10.5)
    assert split.seconds["arms"] == pytest.approx(6.5)
    assert split.seconds["grasps"] == pytest.approx(3.0)
    assert split.seconds[OTHER] == pytest.approx(1.0)
    assert sum(split.seconds.values()) == pytest.approx(split.wall_s)
    assert list(split.seconds)[: len(PHASES)] == list(PHASES)
    assert list(split.seconds)[-1] == OTHER


def test_a_decorated_function_and_an_exception_are_timed(clock: FakeClock) -> None:
    @phase_clock.timed("staging")
    def stage() -> None:
        clock.advance(2.0)
        raise ValueError("no spot")

    with phase_clock.timed("arms"):
        for _ in range(2):
            with pytest.raises(ValueError):
                stage()
        clock.advance(1.0)
    seconds = phase_clock.split().seconds
    assert seconds["staging"] == pytest.approx(4.0) and seconds["arms"] == pytest.approx(1.0)


def test_an_open_phase_counts_up_to_now_and_start_zeroes(clock: FakeClock) -> None:
    with phase_clock.timed("sequence"):
        clock.advance(2.0)
        assert phase_clock.split().seconds["sequence"] == pytest.approx(2.0)
        clock.advance(1.0)
    assert phase_clock.split().seconds["sequence"] == pytest.approx(3.0)
    phase_clock.start()
    split = phase_clock.split()
    assert split.wall_s == 0.0 and not any(split.seconds.values())
    # A phase no stage of the pipeline names is kept, after the pipeline's own.
    with phase_clock.timed("export"):
        clock.advance(1.0)
    assert list(phase_clock.split().seconds)[-2:] == ["export", OTHER]


def test_the_text_names_the_large_phases_largest_first() -> None:
    split = PhaseSplit({"load": 0.1, "grasps": 6.0, "arms": 12.1, OTHER: 1.8}, 20.0)
    assert split.text() == "arms 12.1 s, grasps 6.0 s, other 1.8 s"
    assert PhaseSplit({"load": 0.0}, 0.0).text() == ""
