"""An independent reader of furniplan's URScript programs: lint, servoj targets, I/O.

It knows the subset of URScript the exporter writes and nothing of how it was
written: it parses the text, evaluates each piece function's interpolation as
the controller would, and runs both programs' hand-over functions at the level
of the digital pins they set and wait on.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

BUILTINS = {
    "servoj", "movej", "set_tcp", "set_tool_digital_out", "set_standard_digital_out",
    "get_standard_digital_in", "sync", "textmsg", "sleep", "p", "set_payload",
    "rq_activate_and_wait", "rq_open_and_wait", "rq_close_and_wait", "rq_move_and_wait",
    "rq_move_and_wait_mm",
}  # fmt: skip
KEYWORDS = {
    "def",
    "end",
    "while",
    "if",
    "elif",
    "else",
    "not",
    "and",
    "or",
    "global",
    "True",
    "False",
}
OPENERS = ("def ", "while ", "if ")


def lint(text: str) -> list[str]:
    """Problems: unbalanced blocks, calls to unknown functions, non-finite numbers."""
    problems = []
    depth = 0
    code = [line.split("#", 1)[0] for line in text.splitlines()]
    defined = {m.group(1) for m in re.finditer(r"^\s*def (\w+)\(", text, re.M)}
    for i, line in enumerate(code, 1):
        s = re.sub(r'"[^"]*"', '""', line).strip()
        if not s:
            continue
        if s.startswith(OPENERS):
            if not s.endswith(":"):
                problems.append(f"line {i}: block opener without ':'")
            depth += 1
        elif s == "end":
            depth -= 1
            if depth < 0:
                problems.append(f"line {i}: 'end' without a block")
        for name in re.findall(r"\b([A-Za-z_]\w*)\s*\(", s):
            if name not in BUILTINS | defined | KEYWORDS:
                problems.append(f"line {i}: unknown function {name!r}")
        if re.search(r"\b(nan|inf|NaN|Infinity)\b", s, re.I):
            problems.append(f"line {i}: non-finite number")
        for num in re.findall(r"(?<![\w.])-?\d+\.?\d*(?:e[-+]?\d+)?", s):
            if not math.isfinite(float(num)):
                problems.append(f"line {i}: non-finite number {num}")
    if depth != 0:
        problems.append(f"{depth} block(s) not closed by 'end'")
    return problems


@dataclass
class Program:
    """What a program does, read from its text."""

    constants: dict[str, float]
    pieces: dict[str, tuple[np.ndarray, np.ndarray]]  # name → (T (k,), Q (k, 6))
    main: list[tuple[str, list[str]]]  # the main body's calls: (function, arguments)
    functions: dict[str, list[str]] = field(default_factory=dict)  # name → body lines


def _floats(text: str) -> np.ndarray:
    return np.array([float(x) for x in text.strip("[] ").split(",")])


def parse(text: str) -> Program:
    lines = [
        line.rstrip()
        for line in text.splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    ]
    constants = {m[1]: float(m[2]) for m in re.finditer(r"global (\w+) = ([-\d.e]+)", text)}
    pieces, functions, main = {}, {}, []
    i = 1  # lines[0] opens the program
    while i < len(lines) - 1:
        s = lines[i].strip()
        m = re.match(r"def (\w+)\(", s)
        if m:
            depth, body = 1, []
            while depth:
                i += 1
                b = lines[i].strip()
                depth += b.startswith(OPENERS) - (b == "end")
                body.append(b)
            functions[m[1]] = body
            t = (
                next(b for b in body if b.startswith("T = "))[4:]
                if m[1].startswith("piece_")
                else None
            )
            if t is not None:
                q = next(b for b in body if b.startswith("Q = "))[4:]
                pieces[m[1]] = (_floats(t), _floats(q).reshape(-1, 6))
        elif not s.startswith("global "):
            call = re.match(r"(\w+)\((.*)\)$", s)
            if call:
                args = (
                    [a.strip().strip('"') for a in re.split(r",(?![^\[]*\])", call[2])]
                    if call[2]
                    else []
                )
                main.append((call[1], args))
        i += 1
    return Program(constants, pieces, main, functions)


def servoj_targets(prog: Program) -> tuple[np.ndarray, np.ndarray]:
    """(sample indices (n,), targets (n, 6)) of every servoj the main body streams,
    each evaluated from the piece's T and Q lists as its loop does."""
    rate = prog.constants["RATE"]
    ns, qs = [], []
    for name, args in prog.main:
        if name not in prog.pieces:
            continue
        T, Q = prog.pieces[name]
        for n in range(int(args[0]), int(args[1])):
            t = n / rate
            if len(T) == 1:
                qs.append(Q[0])
            else:
                k = 0
                while k < len(T) - 2 and T[k + 1] <= t:
                    k += 1
                w = min(max((t - T[k]) / (T[k + 1] - T[k]), 0.0), 1.0)
                qs.append((1 - w) * Q[k] + w * Q[k + 1])
            ns.append(n)
    return np.array(ns), np.array(qs)


def events(prog: Program) -> list[tuple[str, str]]:
    """The main body's tool and hand-over calls in order: (function, label)."""
    keep = ("tool_on", "tool_off", "handover_signal", "handover_wait")
    return [(name, args[0]) for name, args in prog.main if name in keep]


def _pin_ops(prog: Program, name: str) -> list[tuple[str, int, bool]]:
    """A hand-over function's pin operations: ("set", pin, value) or ("wait", pin, value),
    read from its body (``while [not] get(...)`` loops wait for the opposite)."""
    ops = []
    for line in prog.functions[name]:
        m = re.match(r"while (not )?get_standard_digital_in\((\w+)\):", line)
        if m:
            ops.append(("wait", int(prog.constants[m[2]]), bool(m[1])))
        m = re.match(r"set_standard_digital_out\((\w+), (True|False)\)", line)
        if m:
            ops.append(("set", int(prog.constants[m[1]]), m[2] == "True"))
    return ops


def simulate_io(
    progs: dict[str, Program], wiring: dict[tuple[str, int], tuple[str, int]]
) -> list[str]:
    """Run the programs' hand-overs on wired pins, one step of whichever can move.

    wiring: (arm, output pin) → (other arm, input pin). Returns the labels in
    the order they complete; raises AssertionError on a deadlock or a pin left high.
    """
    outs: dict[tuple[str, int], bool] = {}
    ins: dict[tuple[str, int], bool] = {}
    queues = {
        arm: [
            (op, label)
            for name, label in events(p)
            if name.startswith("handover")
            for op in _pin_ops(p, name)
        ]
        for arm, p in progs.items()
    }
    done: list[str] = []
    pos = dict.fromkeys(progs, 0)
    while any(pos[a] < len(q) for a, q in queues.items()):
        moved = False
        for arm, queue in queues.items():
            while pos[arm] < len(queue):
                (kind, pin, value), label = queue[pos[arm]]
                if kind == "set":
                    outs[(arm, pin)] = value
                    if (arm, pin) in wiring:
                        ins[wiring[(arm, pin)]] = value
                elif ins.get((arm, pin), False) != value:
                    break
                pos[arm] += 1
                moved = True
                if pos[arm] == len(queue) or queue[pos[arm]][1] != label:
                    done.append(f"{arm}: {label}")
        if not moved:
            stuck = {a: queues[a][pos[a]][1] for a in queues if pos[a] < len(queues[a])}
            raise AssertionError(f"the programs deadlock: {stuck}")
    high = [k for k, v in outs.items() if v]
    assert not high, f"pins left high: {high}"
    return done
