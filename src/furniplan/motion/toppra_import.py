"""``toppra`` without the ``matplotlib.pyplot`` it loads for its plotting helpers.

Two of toppra's modules import ``matplotlib.pyplot`` at their top, only for
methods that plot a profile, which furniplan never calls; loading pyplot (and
matplotlib under it) took about half a second of every plan. ``load`` imports
toppra with a stand-in in its place: the name toppra binds is a module that
imports the real pyplot the first time anything is read from it. The stand-in
is gone from ``sys.modules`` once toppra is loaded, so any later import of
matplotlib (the figures) gets the real one. With matplotlib already loaded
there is nothing to save, and toppra loads as usual.
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType
from typing import Any

_NAMES = ("matplotlib", "matplotlib.pyplot")


class _Deferred(ModuleType):
    """A module standing for ``self.__name__``, imported when first read from."""

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        return getattr(importlib.import_module(self.__name__), attr)


def load() -> ModuleType:
    """Import ``toppra`` and the submodules furniplan uses (``algorithm``,
    ``constraint``); see the module."""
    if "toppra" in sys.modules or any(name in sys.modules for name in _NAMES):
        return _import()
    stand_ins = {name: _Deferred(name) for name in _NAMES}
    stand_ins["matplotlib"].pyplot = stand_ins["matplotlib.pyplot"]  # type: ignore[attr-defined]
    sys.modules.update(stand_ins)
    try:
        return _import()
    finally:
        for name, module in stand_ins.items():
            if sys.modules.get(name) is module:
                del sys.modules[name]


def _import() -> ModuleType:
    import toppra
    import toppra.algorithm
    import toppra.constraint  # noqa: F401

    return toppra
