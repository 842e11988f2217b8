"""Results remembered per part while the part lives (``per_part``), and per objects
named by id (``IdMemo``)."""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import Concatenate, Generic, ParamSpec, TypeVar

from furniplan.geometry.part import Part

_P = ParamSpec("_P")


_R = TypeVar("_R")
_V = TypeVar("_V")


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


class IdMemo(Generic[_V]):
    """Values under keys that name objects (meshes, which hash slowly by content) by
    their ids: each value is kept with the objects themselves, so an id reused by a
    later object is never taken for the earlier one. The oldest of more than
    ``size`` are dropped."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._items: dict[Hashable, tuple[tuple[object, ...], _V]] = {}

    def get(self, key: Hashable, objects: tuple[object, ...]) -> _V | None:
        item = self._items.get(key)
        if item is None or len(item[0]) != len(objects):
            return None
        return item[1] if all(a is b for a, b in zip(item[0], objects, strict=True)) else None

    def put(self, key: Hashable, objects: tuple[object, ...], value: _V) -> None:
        if key not in self._items and len(self._items) >= self._size:
            self._items.pop(next(iter(self._items)))
        self._items[key] = (objects, value)
