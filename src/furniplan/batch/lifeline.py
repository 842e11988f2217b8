"""A batch's workers live no longer than the batch.

A worker asks the kernel for SIGKILL when its parent dies (Linux's
``PR_SET_PDEATHSIG``), and also watches its parent's pid from a thread: the
kernel's signal follows the *thread* that started the worker, not the process,
and other systems have no such signal. A batch stopped by SIGTERM ends as a
Ctrl-C does: its workers are stopped and its finished results kept.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType

PARENT_POLL_S = 0.25
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def die_with_parent(parent_pid: int, death_signal: bool = True) -> None:
    """End this process (SIGKILL) as soon as ``parent_pid`` is no longer its parent.

    death_signal: also ask the kernel for the signal (False: the watch alone, as on
    systems without one).
    """
    if death_signal and sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the signal was asked for
        _die()
    watcher = threading.Thread(
        target=_watch, args=(parent_pid,), name="furniplan-parent-watch", daemon=True
    )
    watcher.start()


def _watch(parent_pid: int) -> None:
    stop = threading.Event()
    while not stop.wait(PARENT_POLL_S):
        if os.getppid() != parent_pid:  # adopted by init or a subreaper: the parent is gone
            _die()


def _die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C is: the batch stops its workers and keeps what finished."""


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """While inside, SIGTERM raises ``Terminated`` in the main thread (elsewhere: no change)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
