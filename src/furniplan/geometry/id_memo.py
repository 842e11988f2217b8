"""``IdMemo``: values remembered under keys that name objects by their ids."""

from __future__ import annotations

from collections.abc import Hashable
from typing import Generic, TypeVar

_V = TypeVar("_V")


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

    def clear(self) -> None:
        self._items.clear()
