"""Results remembered per part while the part lives (``per_part``)."""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import Concatenate, ParamSpec, TypeVar

from furniplan.geometry.part import Part

_P = ParamSpec("_P")


_R = TypeVar("_R")


def per_part(fn: Callable[Concatenate[Part, _P], _R]) -> Callable[Concatenate[Part, _P], _R]:
    """``fn`` remembered per part and arguments while the part lives (a batch worker
    planning assembly after assembly keeps none of the earlier ones)."""
    memo: weakref.WeakKeyDictionary[Part, dict] = weakref.WeakKeyDictionary()

    def cached(part: Part, *args: _P.args, **kwargs: _P.kwargs) -> _R:
        mine = memo.setdefault(part, {})
        key = (args, tuple(sorted(kwargs.items())))
        if key not in mine:
            mine[key] = fn(part, *args, **kwargs)
        return mine[key]

    return cached
