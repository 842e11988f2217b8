"""plan.json's one-pass writer gives the very text of ``json.dumps(indent=1)`` with its
rows of numbers joined onto one line."""

from __future__ import annotations

import json
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from furniplan.io import collapse_rows, rows_json

_scalars = (
    st.none()
    | st.booleans()
    | st.integers(-(10**20), 10**20)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(alphabet='ab[] ,.-0123456789e\n"\\é', max_size=12)
)
_keys = st.text(max_size=6) | st.integers(-5, 5) | st.booleans() | st.none() | st.floats(-2, 2)
_values = st.recursive(
    _scalars,
    lambda inner: (
        st.lists(inner, max_size=5)
        | st.tuples(inner, inner)
        | st.dictionaries(_keys, inner, max_size=4)
    ),
    max_leaves=30,
)


@settings(max_examples=400, deadline=None)
@given(_values)
def test_the_same_text_as_indented_json_with_rows_collapsed(value) -> None:
    assert rows_json(value) == collapse_rows(json.dumps(value, indent=1))


def test_rows_and_their_edges() -> None:
    value = {
        "q": [[0.1, -2.0, 3], [1e-05, -0.0, 12345678901234567890]],
        "mixed": [1, True, None, "x"],
        "odd": [math.nan, 1.0, math.inf],
        "one": [7],
        "empty": [[], {}],
        "text": "[ 1 ,  2 ]",
        3: {"[1,  2]": [False]},
    }
    text = rows_json(value)
    assert text == collapse_rows(json.dumps(value, indent=1))
    assert '"q": [\n  [0.1, -2.0, 3],\n  [1e-05, -0.0, 12345678901234567890]\n ]' in text
