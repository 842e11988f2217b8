"""Running work the deadline cannot interrupt (a matplotlib render) in a process it can stop."""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable
from typing import Any

from furniplan import deadline


def within_deadline(make: Callable[[], bytes]) -> bytes | None:
    """``make()``, or None when the command's deadline passes first (the work is stopped).

    Without a deadline ``make`` runs here. With one, it runs in a forked child (which
    shares this process's memory, so nothing is pickled but the result) that is
    killed at the deadline.
    """
    return Bounded(make).result()


class Bounded:
    """``make()`` begun as ``within_deadline`` runs it, its ``result`` taken later: with a
    deadline, the child works while this process goes on (several figures at once)."""

    def __init__(self, make: Callable[[], bytes]) -> None:
        self._make = make
        self._current = deadline.current()
        self._child: Any = None
        if self._current is None or self._current.passed() or sys.platform == "win32":
            return  # no deadline, or no fork: ``result`` runs it here (or skips it)
        ctx = mp.get_context("fork")
        self._recv, send = ctx.Pipe(duplex=False)
        self._child = ctx.Process(target=_child, args=(make, send), daemon=True)
        self._child.start()
        send.close()

    def result(self) -> bytes | None:
        """``make()``'s bytes, or None when the deadline passed first."""
        current = self._current
        if self._child is None:
            return None if current is not None and current.passed() else self._make()
        assert current is not None
        try:
            while not self._recv.poll(deadline.wait_s(current.left_s())):
                if current.passed():
                    return None
            try:
                ok, value = self._recv.recv()
            except EOFError:  # the child died without an answer
                return None
            if not ok:
                raise RuntimeError(f"drawing a figure failed: {value}")
            return value  # type: ignore[no-any-return]
        finally:
            if self._child.is_alive():
                self._child.kill()
            self._child.join()
            self._recv.close()


def _child(make: Callable[[], bytes], send) -> None:  # type: ignore[no-untyped-def]
    try:
        send.send((True, make()))
    except BaseException as e:  # report, never print: the parent decides
        send.send((False, f"{type(e).__name__}: {e}"))
    finally:
        send.close()
        os._exit(0)
