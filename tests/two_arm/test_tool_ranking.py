"""``--tool auto``'s ranking of the pairs of tools, worked out as far as it is read:
the same order as from the whole table, with fewer verdicts and holds asked for."""

from __future__ import annotations

import random
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.robot import ParallelJawTool, make_tool
from furniplan.two_arm import (
    Coverage,
    PickVerdict,
    RankedPairs,
    ToolPair,
    coverage,
    default_offer,
    ranked_pairs,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOOLS = (make_tool("suction:30"), make_tool("suction:20"), make_tool("2f85"))
PARTS = ("p", "q", "r", "s")
ARMS = ("A", "B")


class Asked(Mapping[Any, Any]):
    """A table that counts what is asked of it and knows only that (``WorkedOut``)."""

    def __init__(self, table: Mapping[Any, Any]) -> None:
        self.table, self.asked = dict(table), {}

    def __getitem__(self, key: Any) -> Any:
        self.asked[key] = self.table[key]
        return self.asked[key]

    def __iter__(self) -> Iterator[Any]:
        return iter(self.table)

    def __len__(self) -> int:
        return len(self.table)

    def known(self, key: Any) -> Any:
        return self.asked.get(key)


def _rows(pairs: list[ToolPair]) -> list[tuple[str, tuple[str, ...], int, int]]:
    return [(p.specs, p.uncovered, p.holds, p.either) for p in pairs]


def _tables(rng: random.Random) -> tuple[dict, dict]:
    picks = {(p, t.spec): PickVerdict(rng.random() < 0.8) for p in PARTS for t in TOOLS}
    holds = {(t.spec, a, p): rng.random() < 0.6 for t in TOOLS for a in ARMS for p in PARTS}
    return picks, holds


@pytest.mark.parametrize("seed", range(40))
def test_the_order_worked_out_as_read_is_that_of_the_whole_table(seed: int) -> None:
    picks, holds = _tables(random.Random(seed))
    whole = ranked_pairs(Coverage(PARTS, TOOLS, picks), ARMS, holds)
    lazy = RankedPairs(Coverage(PARTS, TOOLS, Asked(picks)), ARMS, Asked(holds))
    assert _rows(list(lazy)) == _rows(whole)
    assert len(lazy) == len(whole) == len(TOOLS) ** len(ARMS)
    assert _rows(lazy[-2:]) == _rows(whole[-2:])
    with pytest.raises(IndexError):
        lazy[len(whole)]


def test_the_offers_leave_pairs_out_in_both_orders() -> None:
    picks, holds = _tables(random.Random(7))
    offers = {"A": ["suction:30", "2f85"], "B": ["suction:20"]}
    whole = ranked_pairs(Coverage(PARTS, TOOLS, picks), ARMS, holds, offers)
    lazy = RankedPairs(Coverage(PARTS, TOOLS, Asked(picks)), ARMS, Asked(holds), offers)
    assert len(lazy) == 2
    assert _rows(list(lazy)) == _rows(whole)


def test_the_first_pair_asks_nothing_of_a_tool_that_cannot_rank_first() -> None:
    # Cups pick every part and hold none, jaws hold every part: a pair with the jaws
    # could rank first, until they fail the first part asked; then none of their other
    # verdicts and none of their holds is asked.
    picks = {(p, t.spec): PickVerdict(t.spec != "2f85" or p != "p") for p in PARTS for t in TOOLS}
    holds = {(t.spec, a, p): t.spec == "2f85" for t in TOOLS for a in ARMS for p in PARTS}
    asked_picks, asked_holds = Asked(picks), Asked(holds)
    first = RankedPairs(Coverage(PARTS, TOOLS, asked_picks), ARMS, asked_holds)[0]
    assert first.specs == "A=suction:30,B=suction:30"
    assert [k for k in asked_picks.asked if k[1] == "2f85"] == [("p", "2f85")]
    assert not [k for k in asked_holds.asked if k[0] == "2f85"]


def test_the_table_s_jaw_verdicts_are_searched_only_for_its_top() -> None:
    # The shipped table: both cups pick up every part; the 2F-85 picks the top, its
    # largest part, asked first, only from a rack; the ranking's first pair needs no
    # other jaw search, even were the jaws to hold every part and the cups none.
    assembly = load_assembly(EXAMPLES / "table", units="mm")
    config = PlanConfig()
    cover = coverage(assembly, default_offer(config), config)
    holds = {(t.spec, a, p): isinstance(t, ParallelJawTool)
             for t in cover.tools for a in ARMS for p in cover.parts}  # fmt: skip
    first = RankedPairs(cover, ARMS, holds)[0]
    assert first.specs == "A=suction:30,B=suction:30"
    jaws = next(t for t in cover.tools if isinstance(t, ParallelJawTool))
    searched = [p for p in cover.parts if cover.known(p, jaws) is not None]
    assert searched == ["top"]
    # The jaws pick the top up only standing in a staging rack: no better than none for
    # the ranking, which prefers the cups, picking it from the bare floor.
    assert cover.rack_only("top", jaws) is True
    assert cover.verdicts[("top", jaws.spec)].rack  # asked again: the same verdict
