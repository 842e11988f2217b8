"""``ModelSpec``: a model family's name, options and builder, and option checking."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from furniplan.errors import ConfigError
from furniplan.models.panels import ModelParts

OptionValue = int | float
Options = dict[str, OptionValue]


@dataclass(frozen=True)
class ModelSpec:
    """One parametric furniture family.

    name: the name ``make_model`` and the CLI take.
    summary: one line saying what it is.
    options: option name -> (type, default, help); lengths are millimetres.
    ranges: option name -> (lowest, highest) allowed value, inclusive.
    build: makes the parts from a complete, checked set of options; raises
        ``ConfigError`` naming the options when they do not fit together.
    """

    name: str
    summary: str
    options: Mapping[str, tuple[type, OptionValue, str]]
    ranges: Mapping[str, tuple[OptionValue, OptionValue]]
    build: Callable[[Options], ModelParts]

    def describe_options(self) -> str:
        """One line per option: name, type, range, default and help."""
        lines = []
        for key, (kind, default, text) in self.options.items():
            lo, hi = self.ranges[key]
            lines.append(f"  {key} ({kind.__name__}, {lo}..{hi}, default {default}): {text}")
        return "\n".join(lines)

    def resolve(self, given: Mapping[str, Any]) -> Options:
        """The defaults updated with ``given``, each coerced to its type and range-checked.

        Strings (from a command line) are parsed. Raises ``ConfigError`` naming
        the option and listing the valid ones.
        """
        unknown = sorted(set(given) - set(self.options))
        if unknown:
            raise ConfigError(
                f"model {self.name!r} has no option {', '.join(map(repr, unknown))}; "
                f"its options are:\n{self.describe_options()}"
            )
        resolved: Options = {key: default for key, (_, default, _) in self.options.items()}
        for key, raw in given.items():
            resolved[key] = self._coerce(key, raw)
        return resolved

    def _coerce(self, key: str, raw: Any) -> OptionValue:
        kind, _, _ = self.options[key]
        lo, hi = self.ranges[key]
        where = f"model {self.name!r}, option {key!r}"
        value: OptionValue
        try:
            if isinstance(raw, bool):
                raise TypeError
            if isinstance(raw, str):
                value = kind(raw.strip())
            elif kind is int:
                if float(raw) != int(raw):
                    raise ValueError
                value = int(raw)
            else:
                value = float(raw)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{where}: {raw!r} is not a valid {kind.__name__}; expected a "
                f"{kind.__name__} in {lo}..{hi}. Options:\n{self.describe_options()}"
            ) from None
        if not lo <= value <= hi:
            raise ConfigError(
                f"{where}: {value} is outside the allowed range {lo}..{hi}. "
                f"Options:\n{self.describe_options()}"
            )
        return value


def require(condition: bool, model: str, options: str, message: str) -> None:
    """Raise ``ConfigError`` naming ``options`` of ``model`` unless ``condition`` holds."""
    if not condition:
        raise ConfigError(f"model {model!r}, options {options}: {message}")
