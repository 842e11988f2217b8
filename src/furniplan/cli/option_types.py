"""Argument types of the ``furniplan`` command: each checks one option's value at parse time.

A bad value is refused before any work starts, with the option's valid range
(argparse names the option: ``argument --timeout: ...``), and the CLI exits 1.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path
from typing import NoReturn

from furniplan.cli.exit_codes import ExitCode

SEED_MAX = 2**32 - 1
CUP_MM = (5.0, 200.0)
WORKERS_MAX = 4096
_RAY_ADDRESS = re.compile(r"(ray://)?[A-Za-z0-9][A-Za-z0-9.\-]*:[0-9]{1,5}")


_GIVEN = "_furniplan_options_given"  # namespace attribute: the options seen so far


class _StoreOnce(argparse._StoreAction):
    """argparse's ``store``, but an option given twice with different values is refused:
    argparse would keep the last one silently, and the user meant one of the two."""

    def __call__(self, parser, namespace, values, option_string=None):  # type: ignore[no-untyped-def]
        given = namespace.__dict__.setdefault(_GIVEN, {})
        if self.dest in given and given[self.dest] != values:
            raise argparse.ArgumentError(
                self, f"given twice, as {given[self.dest]!r} and {values!r}; give it once"
            )
        given[self.dest] = values
        setattr(namespace, self.dest, values)


class Parser(argparse.ArgumentParser):
    """argparse, but a bad option exits 1 (bad input): exit 2 means "No Plan Possible";
    and an option given twice with different values is a bad option."""

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[no-untyped-def]
        parsed, rest = super().parse_known_args(args, namespace)
        parsed.__dict__.pop(_GIVEN, None)
        return parsed, rest

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        message = message.removeprefix("argument ")  # "--cup: 0.03: the cup ..."
        self.exit(ExitCode.INPUT, f"{self.prog}: error: {message}\n")


def _number(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; {what}") from None


def seconds(text: str) -> float:
    """A time limit: a finite number of seconds > 0."""
    what = "give a finite number of seconds > 0, e.g. 60"
    value = _number(text, what)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"{text}: {what}")
    return value


def seed(text: str) -> int:
    """A random seed: an integer from 0 to 2**32 - 1."""
    what = f"give an integer from 0 to {SEED_MAX}"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; {what}") from None
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"{text}: {what}")
    return value


def rate_hz(text: str) -> float:
    """A sample rate: from 1 to 10 000 Hz."""
    what = "give a sample rate in Hz from 1 to 10000 (125 for a UR5, 500 for e-Series)"
    return _in_range(text, (1.0, 1e4), what)


def _in_range(text: str, bounds: tuple[float, float], what: str) -> float:
    """``text`` as a number within ``bounds`` (inclusive); ``what`` says what to give."""
    value = _number(text, what)
    if not bounds[0] <= value <= bounds[1]:  # False for NaN too
        raise argparse.ArgumentTypeError(f"{text}: {what}")
    return value


def cup_mm(text: str) -> float:
    """The suction cup's diameter in millimetres, within ``CUP_MM``."""
    lo, hi = CUP_MM
    what = f"the suction cup diameter is in millimetres, from {lo:g} to {hi:g} (e.g. 20)"
    return _in_range(text, CUP_MM, what)


def scale(text: str) -> float:
    """A model's size factor (``--scale``), within ``blueprint.units.SCALE_RANGE``."""
    from furniplan.blueprint.units import SCALE_RANGE

    lo, hi = SCALE_RANGE
    what = f"give the factor to enlarge the model by, from {lo:g} to {hi:g} (e.g. 2)"
    return _in_range(text, SCALE_RANGE, what)


def density(text: str) -> float:
    """The parts' density in kg/m³, within ``plan_options.DENSITY_KG_M3``."""
    from furniplan.plan_options import DENSITY_KG_M3

    lo, hi = DENSITY_KG_M3
    what = (
        f"give the parts' density in kg/m³, from {lo:g} to {hi:g} "
        "(700 particle board, 350 hollow-core board)"
    )
    return _in_range(text, DENSITY_KG_M3, what)


def vacuum(text: str) -> float:
    """The suction cups' vacuum in kPa below ambient, within ``plan_options.VACUUM_KPA``."""
    from furniplan.plan_options import VACUUM_KPA

    lo, hi = VACUUM_KPA
    what = f"give the cups' vacuum in kPa below ambient, from {lo:g} to {hi:g} (e.g. 60)"
    return _in_range(text, VACUUM_KPA, what)


def workers(text: str) -> int:
    """A count of parallel tasks, from 1 to ``WORKERS_MAX``."""
    what = f"give a whole number of parallel tasks from 1 to {WORKERS_MAX}"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number; {what}") from None
    if not 1 <= value <= WORKERS_MAX:
        raise argparse.ArgumentTypeError(f"{text}: {what}")
    return value


def out_dir(text: str) -> Path:
    """An output folder: an existing folder, or a path whose nearest existing parent is a
    writable folder. Never an existing file (it is left untouched)."""
    if not text or "\0" in text:
        raise argparse.ArgumentTypeError(f"{text!r}: give the path of a folder")
    path = Path(text)
    try:
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(
                f"{text}: is a file, not a folder; give a folder (furniplan leaves the file alone)"
            )
        parent = path
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            raise argparse.ArgumentTypeError(
                f"{text}: cannot be made, {parent} is a file; give a folder"
            )
        if not os.access(parent, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{text}: {parent} is not writable; give a folder")
    except OSError as e:  # a name too long, a loop of links, ...
        raise argparse.ArgumentTypeError(f"{text}: not a usable folder ({e.strerror})") from None
    return path


def tools(text: str) -> str:
    """``--tool``: one tool for both arms, or ``ARM=TOOL`` items naming each arm at most once.
    Kept as given (a batch record compares it); ``plan_options.plan_config`` reads it."""
    from furniplan.errors import ConfigError
    from furniplan.robot.tool_specs import parse_tools

    try:
        parse_tools(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("--tool ")) from None
    return text


def existing_file(text: str) -> Path:
    """An input file that must exist (``--staging``)."""
    return _existing(text, "a JSON file")


def cell_file(text: str) -> Path:
    """A cell file that must exist (``--cell``); its contents are checked when read."""
    return _existing(text, "a cell file (YAML or JSON)")


def _existing(text: str, what: str) -> Path:
    path = Path(text)
    try:
        ok = path.is_file()
    except OSError:
        ok = False
    if not ok:
        raise argparse.ArgumentTypeError(f"{text}: no such file; give the path of {what}")
    return path


def ray_address(text: str) -> str:
    """``local``, ``auto``, ``ray://host:port`` or ``host:port``."""
    # A path here is the first PATH, taken by ``--ray`` (``--ray data/``); batch moves it back.
    if text in ("local", "auto") or _RAY_ADDRESS.fullmatch(text) or Path(text).exists():
        return text
    raise argparse.ArgumentTypeError(
        f"{text!r}: give no address (a local Ray), 'auto' (the running cluster), or ray://HOST:PORT"
    )
