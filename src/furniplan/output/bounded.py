"""Running work the deadline cannot interrupt (a matplotlib render) in a process it can stop."""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable

from furniplan import deadline


def within_deadline(make: Callable[[], bytes]) -> bytes | None:
    """``make()``, or None when the command's deadline passes first (the work is stopped).

    Without a deadline ``make`` runs here. With one, it runs in a forked child (which
    shares this process's memory, so nothing is pickled but the result) that is
    killed at the deadline.
    """
    current = deadline.current()
    if current is None:
        return make()
    if current.passed():
        return None
    if sys.platform == "win32":  # no fork: run here and accept the overrun
        return make()
    recv, send = mp.get_context("fork").Pipe(duplex=False)
    child = mp.get_context("fork").Process(target=_child, args=(make, send), daemon=True)
    child.start()
    send.close()
    try:
        while not recv.poll(deadline.wait_s(current.left_s())):
            if current.passed():
                return None
        try:
            ok, value = recv.recv()
        except EOFError:  # the child died without an answer
            return None
        if not ok:
            raise RuntimeError(f"drawing a figure failed: {value}")
        return value  # type: ignore[no-any-return]
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        recv.close()


def _child(make: Callable[[], bytes], send) -> None:  # type: ignore[no-untyped-def]
    try:
        send.send((True, make()))
    except BaseException as e:  # report, never print: the parent decides
        send.send((False, f"{type(e).__name__}: {e}"))
    finally:
        send.close()
        os._exit(0)
