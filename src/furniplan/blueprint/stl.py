"""Strict STL reading, binary and ASCII.

trimesh reads a truncated binary STL or a misspelt ASCII STL without
complaint and returns garbage, so STL files are parsed here: the binary
triangle count must agree with the file size, and ASCII files must follow the
grammar, with the offending line named otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import BlueprintError

_HEADER_BYTES = 84
_RECORD_BYTES = 50
_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


@dataclass(frozen=True)
class StlSolid:
    """One ``solid`` of an STL file.

    name: the solid's name ("" when unnamed; binary files have one unnamed solid).
    triangles: (n, 3, 3) float, triangle corners in file units.
    """

    name: str
    triangles: NDArray[np.float64]


def binary_triangle_count(path: Path) -> int | None:
    """The triangle count a binary STL's header announces, when the file's size agrees
    with it (a text STL, another format or an unreadable file: None). Reads 84 bytes."""
    try:
        with open(path, "rb") as f:
            head = f.read(_HEADER_BYTES)
        size = path.stat().st_size
    except OSError:
        return None
    if len(head) < _HEADER_BYTES:
        return None
    count = int(np.frombuffer(head, dtype="<u4", count=1, offset=80)[0])
    return count if size == _HEADER_BYTES + _RECORD_BYTES * count else None


def read_stl(path: Path) -> tuple[StlSolid, ...]:
    """The solids of the STL file at ``path``; ``BlueprintError`` if it is malformed."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise BlueprintError(f"{path}: cannot read the file ({exc.strerror or exc}).") from exc
    if _looks_binary(data):
        return (_read_binary(path, data),)
    if _is_text(data):
        return _read_ascii(path, data)
    if len(data) < _HEADER_BYTES:
        raise BlueprintError(
            f"{path}: not an STL file: {len(data)} bytes is shorter than the 84-byte binary "
            "header, and the text does not start with 'solid'. Re-export it as STL."
        )
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    expected = _HEADER_BYTES + _RECORD_BYTES * count
    raise BlueprintError(
        f"{path}: truncated or corrupt binary STL: the header announces {count} triangles "
        f"({expected} bytes) but the file has {len(data)} bytes. Re-export the file."
    )


def _looks_binary(data: bytes) -> bool:
    """Binary when the triangle count matches the size, unless the bytes are plain text."""
    if len(data) < _HEADER_BYTES:
        return False
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if len(data) != _HEADER_BYTES + _RECORD_BYTES * count:
        return False
    # Some exporters start binary headers with "solid" too; binary floats are not text.
    return not _is_text(data)


def _is_text(data: bytes) -> bool:
    """Whether ``data`` reads as an ASCII STL: text (no NUL byte) starting with 'solid'.

    Binary STL nearly always holds NUL bytes (the per-triangle attribute is 0).
    """
    return data.lstrip()[:5].lower() == b"solid" and b"\0" not in data


def _read_binary(path: Path, data: bytes) -> StlSolid:
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    records = np.frombuffer(data, dtype=_RECORD, count=count, offset=_HEADER_BYTES)
    return StlSolid(name="", triangles=records["vertices"].astype(np.float64))


class _Lines:
    """Non-blank lines of an ASCII STL as token lists, with 1-based line numbers."""

    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.items = [(i + 1, line.split()) for i, line in enumerate(text.splitlines())]
        self.items = [(n, tokens) for n, tokens in self.items if tokens]
        self.pos = 0

    def done(self) -> bool:
        return self.pos >= len(self.items)

    def take(self, keyword: str) -> tuple[int, list[str]]:
        """The next line, which must start with ``keyword``."""
        if self.done():
            raise BlueprintError(
                f"{self.path}: ASCII STL ends early: expected '{keyword}' after the last line. "
                "The file is truncated; re-export it."
            )
        number, tokens = self.items[self.pos]
        words = keyword.split()
        # Two-word keywords ("outer loop") are checked whole; "facet normal" is checked
        # by the caller, which knows the numbers follow.
        expected = words if keyword != "facet normal" else words[:1]
        if [t.lower() for t in tokens[: len(expected)]] != expected:
            self.fail(number, f"expected '{keyword}', found '{' '.join(tokens)[:60]}'")
        self.pos += 1
        return number, tokens

    def peek(self) -> str:
        return self.items[self.pos][1][0].lower() if not self.done() else ""

    def fail(self, number: int, what: str) -> None:
        raise BlueprintError(
            f"{self.path}: ASCII STL syntax error on line {number}: {what}. "
            "Fix the file or re-export it (binary STL is safer)."
        )

    def numbers(self, number: int, tokens: list[str], skip: int) -> list[float]:
        """The three numbers after the first ``skip`` tokens of a line."""
        values = tokens[skip:]
        if len(values) != 3:
            self.fail(number, f"expected 3 numbers after '{' '.join(tokens[:skip])}'")
        try:
            return [float(v) for v in values]
        except ValueError:
            self.fail(number, f"not a number in '{' '.join(tokens)[:60]}'")
            raise  # unreachable: fail raises


def _read_ascii(path: Path, data: bytes) -> tuple[StlSolid, ...]:
    # Names may be UTF-8 or Latin-1; a stray byte elsewhere fails the grammar below.
    text = data.decode("utf-8", errors="replace")
    lines = _Lines(path, text)
    solids: list[StlSolid] = []
    while not lines.done():
        _, head = lines.take("solid")
        corners: list[list[float]] = []
        while lines.peek() == "facet":
            number, tokens = lines.take("facet normal")
            if len(tokens) < 2 or tokens[1].lower() != "normal":
                lines.fail(number, "expected 'facet normal nx ny nz'")
            lines.numbers(number, tokens, 2)
            lines.take("outer loop")
            for _ in range(3):
                number, tokens = lines.take("vertex")
                corners.append(lines.numbers(number, tokens, 1))
            lines.take("endloop")
            lines.take("endfacet")
        lines.take("endsolid")
        triangles = np.array(corners, dtype=np.float64).reshape(-1, 3, 3)
        solids.append(StlSolid(name=" ".join(head[1:]), triangles=triangles))
    return tuple(solids)
