"""What a run cost: ``--profile``, a cProfile of the command's run written as a
``.prof`` file that standard tools read (``python -m pstats FILE``, snakeviz,
gprof2dot); and the seconds per phase and peak memory that ``--json`` reports."""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import marshal
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from furniplan import phase_clock
from furniplan.errors import ConfigError
from furniplan.memory import peak_rss_mb
from furniplan.output.files import write_atomic


def run_times() -> dict[str, Any]:
    """For ``--json``: wall seconds per phase (``phase_clock``) and in all since the
    command started, and the process's peak memory (MiB)."""
    split = phase_clock.split()
    return {"phase_s": split.to_dict(), "wall_s": round(split.wall_s, 3),
            "peak_rss_mb": peak_rss_mb()}  # fmt: skip


def profile_path(args: argparse.Namespace) -> Path | None:
    """Where ``--profile`` writes: ``plan``'s ``--out`` folder, or beside the plan file
    ``validate`` reads; None without ``--profile``. ``ConfigError`` for ``plan`` with
    nowhere to write."""
    if not getattr(args, "profile", False):
        return None
    if args.command == "validate":
        return Path(args.plan).parent / "validate.prof"
    if args.out is None:
        raise ConfigError("--profile writes DIR/plan.prof: give the output folder with --out DIR")
    return Path(args.out) / "plan.prof"


@contextlib.contextmanager
def profiled(path: Path | None) -> Iterator[None]:
    """Profile the work inside into ``path`` (nothing for None), written whole also when
    the work fails: a refusal or a timeout is what one most wants to see into."""
    if path is None:
        yield
        return
    profiler = cProfile.Profile()
    profiler.enable()
    try:
        yield
    finally:
        profiler.disable()
        profiler.create_stats()
        # The bytes Profile.dump_stats writes, renamed into place whole.
        try:
            write_atomic(path, marshal.dumps(profiler.stats))  # type: ignore[attr-defined]
        except OSError as err:  # the command's own outcome stands
            sys.stderr.write(f"warning: --profile: could not write {path}: {err}\n")
