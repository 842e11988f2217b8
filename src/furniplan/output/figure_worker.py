"""The plan's figures drawn by a process begun before the plan is made.

Loading matplotlib takes about half a second, which ``write_outputs`` would spend
once the plan is found. ``FigureWorker`` forks, once the assembly is loaded, a
process that loads it while the planner works (on a core of its own), then waits
for the plan; sent it, it draws each figure as ``write_outputs`` does (``Bounded``:
in a child of its own, stopped at the command's deadline) and sends back their
bytes. It draws from the assembly it was forked with and a copy of the plan, so
the figures are those ``write_outputs`` draws itself, byte for byte.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable
from typing import Any

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan

GRACE_S = 2.0  # past the deadline, for the worker to say its figures were stopped
FIGURE_NAMES = ("exploded.png", "storyboard.png")
PAGE_NAME = "plan.html"


def figure_makers(
    plan: Plan, assembly: Assembly, metadata: dict[str, str]
) -> tuple[tuple[str, Callable[[], bytes]], ...]:
    """Each figure's file name and the call that draws its PNG bytes."""
    from furniplan.output.draw3d import png_bytes
    from furniplan.output.figures import exploded_figure, storyboard_figure

    return (
        ("exploded.png", lambda: png_bytes(exploded_figure(plan, assembly), metadata=metadata)),
        (
            "storyboard.png",
            lambda: png_bytes(storyboard_figure(plan, assembly), dpi=90, metadata=metadata),
        ),
    )


class FigureWorker:
    """A forked process that loads the figures' modules now and draws the figures of
    the plan ``send`` gives it later (see the module). Without a deadline or a fork
    it is not started, and ``send`` says so: the caller draws them itself."""

    def __init__(self, assembly: Assembly) -> None:
        self.assembly = assembly
        self._child: Any = None
        current = deadline.current()
        if current is None or current.passed() or sys.platform == "win32":
            return
        ctx = mp.get_context("fork")
        self._recv, child_send = ctx.Pipe(duplex=False)
        child_recv, self._send = ctx.Pipe(duplex=False)
        # Not a daemon, which could not begin the drawings' own processes: ``close``
        # stops it, and it ends by itself when this process closes the pipe or exits.
        self._child = ctx.Process(target=_serve, args=(assembly, child_recv, child_send))
        self._child.start()
        child_send.close()
        child_recv.close()

    def send(self, plan: Plan, metadata: dict[str, str], page_id: str | None = None) -> bool:
        """Give the worker ``plan`` to draw (``metadata``: the PNGs' text chunks) and,
        with ``page_id`` (the plan's id), its replay page (``PAGE_NAME``) to make while
        the figures draw; False when it was never started or has gone (the caller draws
        the figures and makes the page)."""
        if self._child is None:
            return False
        try:
            self._send.send((plan, metadata, page_id))
        except OSError:  # the worker died
            self.close()
            return False
        return True

    def result(self) -> dict[str, bytes | None] | None:
        """The figures sent (file name → PNG bytes, None for one the deadline stopped)
        and the page when asked for (``PAGE_NAME`` → its bytes; absent when the worker
        did not answer by the deadline); None when the worker died before answering
        (the caller draws them)."""
        if self._child is None:
            return None
        current = deadline.current()
        assert current is not None  # the worker starts only with one
        try:
            # The worker stops its drawings at the deadline and answers; past it by
            # ``GRACE_S`` without an answer, it is stopped here.
            while not self._recv.poll(deadline.wait_s(current.left_s() + GRACE_S)):
                if current.left_s() + GRACE_S <= 0.0:
                    return dict.fromkeys(FIGURE_NAMES)
            ok, value = self._recv.recv()
        except (EOFError, OSError):
            return None
        finally:
            self.close()
        if not ok:
            raise RuntimeError(f"drawing a figure failed: {value}")
        return value  # type: ignore[no-any-return]

    def close(self) -> None:
        """Stop the worker (it has answered, or is no longer wanted)."""
        if self._child is None:
            return
        child, self._child = self._child, None
        if child.is_alive():
            child.kill()
        child.join()
        self._send.close()
        self._recv.close()


def _serve(assembly: Assembly, recv: Any, send: Any) -> None:
    """The worker: load the figures' modules, then draw the one plan it is sent."""
    from furniplan.output.bounded import Bounded

    try:
        import jsonschema  # noqa: F401 - the page reads the plan's cell record by its schema

        import furniplan.output.draw3d  # noqa: F401
        import furniplan.output.figures  # noqa: F401
        from furniplan.output.html import replay_html

        try:
            plan, metadata, page_id = recv.recv()
        except EOFError:  # not wanted after all
            return
        started = {name: Bounded(make) for name, make in figure_makers(plan, assembly, metadata)}
        # Here while the figures draw in their own processes, as write_outputs would.
        page = {} if page_id is None else {PAGE_NAME: replay_html(plan, assembly, plan_id=page_id)}
        drawn = {name: bounded.result() for name, bounded in started.items()}
        send.send((True, {name: text.encode() for name, text in page.items()} | drawn))
    except BaseException as e:  # report, never print: the parent decides
        send.send((False, f"{type(e).__name__}: {e}"))
    finally:
        send.close()
        os._exit(0)
