"""plan.json's text: JSON indented by one space, each innermost list of numbers on
one line (``[0.1, -2.0, 3]``), so joint tables stay readable.

``rows_json(data)`` is exactly ``collapse_rows(json.dumps(data, indent=1))``, the
indented text with every row of numbers joined back onto one line, written in one
pass: ``json.dumps`` indents in pure Python, one generator step per number, and
the rows were then found again in its text by a regular expression.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

# An innermost list of numbers, spread over lines by ``indent``.
NUMBER_ROW = re.compile(r"\[\s*((?:-?[0-9][0-9.eE+-]*,\s*)*-?[0-9][0-9.eE+-]*)\s*\]")

_encode_str = json.encoder.encode_basestring_ascii  # type: ignore[attr-defined]
_float_repr = float.__repr__
_int_repr = int.__repr__


def collapse_rows(text: str) -> str:
    """``text`` (indented JSON) with every innermost list of numbers on one line."""
    return NUMBER_ROW.sub(lambda m: "[" + " ".join(m.group(1).split()) + "]", text)


def rows_json(data: Any) -> str:
    """``collapse_rows(json.dumps(data, indent=1))``, made in one pass."""
    out: list[str] = []
    _value(data, "\n", out)
    return "".join(out)


def _float(x: float) -> str:
    if x != x:
        return "NaN"
    if x == math.inf:
        return "Infinity"
    if x == -math.inf:
        return "-Infinity"
    return _float_repr(x)


def _string(s: str) -> str:
    text: str = _encode_str(s)
    # The rows were found in the whole text, so inside strings too.
    return collapse_rows(text) if "[" in text else text


def _row(items: list[Any] | tuple[Any, ...]) -> str | None:
    """The one-line text of a list of finite numbers (not booleans), else None."""
    parts = []
    for x in items:
        if isinstance(x, float):
            if not math.isfinite(x):
                return None
            parts.append(_float_repr(x))
        elif isinstance(x, int) and x is not True and x is not False:
            parts.append(_int_repr(x))
        else:
            return None
    return "[" + ", ".join(parts) + "]"


def _value(o: Any, newline: str, out: list[str]) -> None:
    """Append the text of ``o`` at the depth whose line break (and indent) is ``newline``."""
    if isinstance(o, str):
        out.append(_string(o))
    elif o is None:
        out.append("null")
    elif o is True:
        out.append("true")
    elif o is False:
        out.append("false")
    elif isinstance(o, int):
        out.append(_int_repr(o))
    elif isinstance(o, float):
        out.append(_float(o))
    elif isinstance(o, (list, tuple)):
        if not o:
            out.append("[]")
            return
        row = _row(o)
        if row is not None:
            out.append(row)
            return
        inner = newline + " "
        out.append("[")
        for i, x in enumerate(o):
            out.append(inner if i == 0 else "," + inner)
            _value(x, inner, out)
        out.append(newline + "]")
    elif isinstance(o, dict):
        if not o:
            out.append("{}")
            return
        inner = newline + " "
        out.append("{")
        for i, (k, v) in enumerate(o.items()):
            out.append(inner if i == 0 else "," + inner)
            out.append(_string(_key(k)) + ": ")
            _value(v, inner, out)
        out.append(newline + "}")
    else:
        raise TypeError(f"Object of type {type(o).__name__} is not JSON serializable")


def _key(k: Any) -> str:
    """A dict key as ``json.dumps`` writes it (before quoting)."""
    if isinstance(k, str):
        return k
    if isinstance(k, float):
        return _float(k)
    if k is True:
        return "true"
    if k is False:
        return "false"
    if k is None:
        return "null"
    if isinstance(k, int):
        return _int_repr(k)
    raise TypeError(f"keys must be str, int, float, bool or None, not {type(k).__name__}")
