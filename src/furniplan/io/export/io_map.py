"""Which pins each controller uses: the tool outputs and the hand-over wiring.

Defaults, the same on both controllers (wire A's DO0 → B's DI0, A's DO1 → B's
DI1, B's DO0 → A's DI0, B's DO1 → A's DI1):

- ``vacuum_out`` 0: tool digital output that turns the suction on;
- ``signal_out`` 0 / ``signal_in`` 0: standard digital output raised at a
  hand-over, and the input wired from the other controller's;
- ``ack_out`` 1 / ``ack_in`` 1: the waiting side's acknowledgement, and the
  input wired from the other controller's.

``--io FILE`` is JSON: these keys at the top level (both arms) and/or under
"A" / "B" (that arm), e.g. ``{"vacuum_out": 1, "B": {"signal_in": 4}}``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from furniplan.errors import ConfigError

STANDARD_PINS = range(8)
TOOL_PINS = range(2)


@dataclass(frozen=True)
class ArmIO:
    vacuum_out: int = 0
    signal_out: int = 0
    ack_out: int = 1
    signal_in: int = 0
    ack_in: int = 1

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


KEYS = tuple(f.name for f in fields(ArmIO))


def _check(arm: str, io: ArmIO, where: str) -> ArmIO:
    if io.vacuum_out not in TOOL_PINS:
        raise ConfigError(f"{where}: arm {arm} vacuum_out {io.vacuum_out}: tool outputs are 0 or 1")
    for key in KEYS[1:]:
        if getattr(io, key) not in STANDARD_PINS:
            raise ConfigError(
                f"{where}: arm {arm} {key} {getattr(io, key)}: standard digital I/O is 0 to 7"
            )
    if io.signal_out == io.ack_out or io.signal_in == io.ack_in:
        raise ConfigError(f"{where}: arm {arm} uses one pin for both signal and ack; give two")
    return io


def _apply(io: ArmIO, values: Any, where: str) -> ArmIO:
    if not isinstance(values, dict):
        raise ConfigError(f"{where}: expected an object of pins, got {values!r}")
    for key, value in values.items():
        if key not in KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}; the pins are {', '.join(KEYS)}")
        if not isinstance(value, int) or isinstance(value, bool):
            raise ConfigError(f"{where}: {key} must be a pin number, got {value!r}")
        io = replace(io, **{key: value})
    return io


def read_io(path: Path | None, arms: list[str]) -> dict[str, ArmIO]:
    """arm → its pins: the defaults, changed by the JSON file at ``path``."""
    if path is None:
        return {arm: ArmIO() for arm in arms}
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"--io {path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"--io {path}: not a readable JSON file ({e})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"--io {path}: expected a JSON object of pins")
    shared = {k: v for k, v in data.items() if k not in arms}
    out = {}
    for arm in arms:
        io = _apply(ArmIO(), shared, f"--io {path}")
        io = _apply(io, data.get(arm, {}), f"--io {path}: {arm!r}")
        out[arm] = _check(arm, io, f"--io {path}")
    return out
