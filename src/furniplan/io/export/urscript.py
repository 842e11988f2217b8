"""One URScript program per arm: the plan's timed trajectory as a ``servoj`` stream.

Each piece of a segment (at most ``MAX_WAYPOINTS`` waypoints, so every list
holds at most 600 joint values) is one function over its own waypoint list
that interpolates the samples it is asked for (``PlanTimeline.q_at``, the
same operations) and streams them with ``servoj`` at the rate. The main body
is one line per run of samples, tool change and hand-over, so a program grows
with the plan's waypoints, not with its samples. UR publishes no fixed size
limit for a script; the controller compiles the whole program before it
runs, so furniplan refuses to write one over ``MAX_PROGRAM_BYTES``.

``SPEED`` at the top of a program slows its clock (0.1: everything at 10 %,
the same path, hand-overs and tool dwells included). The program starts with
an untimed ``movej`` to the plan's first pose, then meets the other
controller at the start hand-over, so both clocks start together.
"""

from __future__ import annotations

import math
import re

import numpy as np

from furniplan.errors import ConfigError
from furniplan.io.export.handover import Handover
from furniplan.io.export.io_map import ArmIO
from furniplan.io.export.payload import ArmPayloads, Payload
from furniplan.io.export.program import ArmProgram, Instant, Run
from furniplan.io.export.sampler import Piece
from furniplan.io.export.source import PlanSource, ToolSpec
from furniplan.plan import PLAN_FORMAT_VERSION
from furniplan.sim.arms import plan_geometry

URSCRIPT_FORMAT_VERSION = "1.0"
MAX_PROGRAM_BYTES = 4_000_000
LOOKAHEAD_S = 0.1  # servoj smoothing (UR default); the tracking lag it adds is ~ this
GAIN = 300  # servoj proportional gain (UR default)
START_SPEED_RAD_S, START_ACCEL_RAD_S2 = 0.3, 0.5  # the untimed move to the first pose


def num(x: float) -> str:
    """A float as URScript reads it, to 12 significant digits, always with a point
    (a list holds one type, and an int divides as an int)."""
    if not math.isfinite(x):
        raise ConfigError(f"the plan holds a non-finite number ({x!r}); re-plan it")
    text = f"{float(x):.12g}"
    return text if any(c in text for c in ".en") else text + ".0"


def _list(values: np.ndarray) -> str:
    return "[" + ", ".join(num(v) for v in np.ravel(values)) + "]"


def _set_payload(payload: Payload) -> str:
    """The controller's payload: kg, and its centre of gravity in the flange frame (m)."""
    return f"  set_payload({num(payload.mass_kg)}, {_list(np.array(payload.cog_m))})"


def _ident(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", text).strip("_") or "plan"


def _text(text: str) -> str:
    return '"' + re.sub(r"[^A-Za-z0-9 _.:>\'-]", "_", text) + '"'


def _header(
    source: PlanSource, arm: str, prog: ArmProgram, io: ArmIO, clearance: tuple[float, str]
) -> list[str]:
    tool, samples = source.tools[arm], prog.samples
    geometry = plan_geometry(source.plan, with_tools=False)
    lim = geometry.limits(arm)
    limits = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in zip(lim.lower, lim.upper, strict=True))
    speeds = ", ".join(f"{v:.4f}" for v in lim.speed)
    cup = f", cup {tool.cup_diameter_m * 1e3:.0f} mm" if tool.cup_diameter_m else ""
    base = source.plan.T_world_base[arm][:3, 3]
    return [
        f"# furniplan URScript {URSCRIPT_FORMAT_VERSION}: arm {arm} of plan {source.name!r} "
        f"(plan.json format {PLAN_FORMAT_VERSION})",
        f"# arm model: {geometry.model_of(arm).upper()}, base at "
        f"({base[0]:.3f}, {base[1]:.3f}, {base[2]:.3f}) m in the plan's world",
        f"# tool: {tool.kind}{cup}; TCP offset p[0, 0, {num(tool.length_m)}, 0, 0, 0] "
        "(metres along the flange z axis)",
        f"# joint limits used: q in [{limits}] rad, speed <= [{speeds}] rad/s",
        f"# smallest clearance: {clearance[0] * 1e3:.1f} mm ({clearance[1]}); the cell's "
        "tracking error must stay well below it",
        f"# {len(samples.times)} samples at {num(samples.rate_hz)} Hz over "
        f"{samples.times[-1]:.3f} s; joint order: base, shoulder, elbow, wrist 1-3 (rad)",
        f"# I/O: suction on tool DO{io.vacuum_out}; hand-over: signal out DO{io.signal_out}, "
        f"ack out DO{io.ack_out}, the other's signal in DI{io.signal_in}, its ack in DI{io.ack_in}",
        *_changes_header(source, arm),
        "# run it as a whole script (secondary interface, or a Script file in PolyScope);",
        "# set SPEED = 0.1 below for a dry run at 10 % speed",
    ]


def _changes_header(source: PlanSource, arm: str) -> list[str]:
    """The header lines of an arm that changes tools: its tools and the lock output."""
    tools = source.tool_set(arm)
    if not tools:
        return []
    changes = [e for e in source.plan.tool_changes if e.arm == arm]
    return [
        f"# tool changes: {len(changes)} at the arm's stand, tools {', '.join(tools)}; the "
        f"changer's coupling locked by standard DO{source.changer_lock_out(arm)} (high: locked)",
    ]


def _tool_functions(tool: ToolSpec, on: str = "tool_on", off: str = "tool_off") -> list[str]:
    """The tool's I/O as script functions ``on(part)`` and ``off(part[, mm])``."""
    if tool.is_suction:
        return [
            f"  def {on}(part):",
            "    set_tool_digital_out(VACUUM_OUT, True)",
            '    textmsg("suction on ", part)',
            "  end",
            f"  def {off}(part):",
            "    set_tool_digital_out(VACUUM_OUT, False)",
            '    textmsg("suction off ", part)',
            "  end",
        ]
    # A parallel gripper through the Robotiq URCap's script functions. It opens only
    # as wide as the plan was checked with: round the part, by the open margin.
    return [
        f"  def {on}(part):",
        "    rq_close_and_wait()",
        '    textmsg("gripper closed on ", part)',
        "  end",
        f"  def {off}(part, mm):",
        "    rq_move_and_wait_mm(mm)",
        '    textmsg("gripper open, let go of ", part)',
        "  end",
        "  def jaws_open(part, mm):",
        "    rq_move_and_wait_mm(mm)",
        '    textmsg("gripper open round ", part)',
        "  end",
    ]


HANDOVER_FUNCTIONS = [
    "  # Rendezvous with the other controller: the arm reaching a milestone raises",
    "  # SIGNAL_OUT and waits for the other's ack; the waiting arm acks, waits for",
    "  # the signal to drop, and drops its ack. Every pin ends low.",
    "  def handover_signal(label):",
    "    while get_standard_digital_in(ACK_IN):",
    "      sync()",
    "    end",
    "    set_standard_digital_out(SIGNAL_OUT, True)",
    "    while not get_standard_digital_in(ACK_IN):",
    "      sync()",
    "    end",
    "    set_standard_digital_out(SIGNAL_OUT, False)",
    '    textmsg("hand-over done: ", label)',
    "  end",
    "  def handover_wait(label):",
    '    textmsg("hand-over wait: ", label)',
    "    while not get_standard_digital_in(SIGNAL_IN):",
    "      sync()",
    "    end",
    "    set_standard_digital_out(ACK_OUT, True)",
    "    while get_standard_digital_in(SIGNAL_IN):",
    "      sync()",
    "    end",
    "    set_standard_digital_out(ACK_OUT, False)",
    "  end",
]


def _piece_function(piece: Piece) -> list[str]:
    """The piece's waypoints and the loop streaming samples n0..n1-1 of it."""
    part = f", part {piece.part}" if piece.part else ""
    head = [
        f"  # {piece.kind}{part}: {piece.times[0]:.3f}-{piece.times[-1]:.3f} s, "
        f"{len(piece.times)} waypoints",
        f"  def piece_{piece.index}(n0, n1):",
        f"    T = {_list(piece.times)}",
        f"    Q = {_list(piece.q)}",
        "    n = n0",
    ]
    if len(piece.times) == 1:  # one waypoint: hold it
        hold = ", ".join(f"Q[{j}]" for j in range(6))
        return head + [
            "    while n < n1:",
            f"      servoj([{hold}], 0, 0, DT / SPEED, LOOKAHEAD, GAIN)",
            "      n = n + 1",
            "    end",
            "  end",
        ]
    q = ", ".join(f"(1.0 - w) * Q[i + {j}] + w * Q[i + {j + 6}]" for j in range(6))
    return head + [
        "    k = 0",
        "    while n < n1:",
        "      t = n / RATE",
        f"      while k < {len(piece.times) - 2} and T[k + 1] <= t:",
        "        k = k + 1",
        "      end",
        "      w = (t - T[k]) / (T[k + 1] - T[k])",
        "      if w < 0.0:",
        "        w = 0.0",
        "      elif w > 1.0:",
        "        w = 1.0",
        "      end",
        "      i = 6 * k",
        f"      servoj([{q}], 0, 0, DT / SPEED, LOOKAHEAD, GAIN)",
        "      n = n + 1",
        "    end",
        "  end",
    ]


# A plan with tool changes: each kind's own tool I/O, named apart, and a routine per
# change at the stand (the changer's lock output, the tools' own I/O, the new TCP).
_CHANGING_NAMES = {"suction": ("cup_on", "cup_off"), "jaws": ("jaws_close", "jaws_release")}


def _kind(tool: ToolSpec) -> str:
    return "suction" if tool.is_suction else "jaws"


def _change_routines(changes: list[Instant], tools: dict[str, ToolSpec]) -> list[str]:
    """Per tool change k (its two instants, in order): ``tool_leave_k`` as the arm docks
    (the old tool's I/O made safe, the lock output low: the stand takes it) and
    ``tool_take_k`` as the change ends (the lock output high on the new tool, its TCP,
    the gripper activated and opened)."""
    out: list[str] = []
    for k, op in enumerate(changes, start=1):
        old, new = tools[op.from_tool], tools[op.tool]
        out.append(f"  # tool change {k} at the stand: {op.from_tool} -> {op.tool} "
                   f"(for part {op.part})")  # fmt: skip
        out.append(f"  def tool_leave_{k}():")
        out.append("    set_tool_digital_out(VACUUM_OUT, False)" if old.is_suction
                   else "    rq_open_and_wait()")  # fmt: skip
        out += [
            "    set_standard_digital_out(LOCK_OUT, False)",
            f"    textmsg({_text(f'tool change: {op.from_tool} left on the stand')})",
            "  end",
            f"  def tool_take_{k}():",
            "    set_standard_digital_out(LOCK_OUT, True)",
            f"    set_tcp(p[0, 0, {num(new.length_m)}, 0, 0, 0])",
        ]
        if new.is_suction:
            out.append("    set_tool_digital_out(VACUUM_OUT, False)")
        else:
            out += ["    rq_activate_and_wait()", "    rq_open_and_wait()"]
        out += [f"    textmsg({_text(f'tool change: {op.tool} locked on')})", "  end"]
    return out


def _changing_main(
    prog: ArmProgram,
    found: tuple[Handover, ...],
    tools: dict[str, ToolSpec],
    first: str,
    payloads: ArmPayloads,
) -> list[str]:
    """``_main`` of an arm that changes tools: each tool event in the words of the tool
    on the arm then, each change's routines at its instants."""
    out = [
        "  # untimed move to the plan's first pose, then start with the other arm",
        f"  movej({_list(prog.samples.q[0])}, a={num(START_ACCEL_RAD_S2)}, "
        f"v={num(START_SPEED_RAD_S)})",
        "  set_standard_digital_out(LOCK_OUT, True)",
    ]
    tool = tools[first]
    if not tool.is_suction:
        out += ["  rq_activate_and_wait()", "  rq_open_and_wait()"]
    k = 0
    for op in prog.ops:
        if isinstance(op, Run):
            out.append(f"  piece_{op.piece}({op.n0}, {op.n1})")
        elif op.what == "tool_unlock":
            k += 1
            out.append(f"  tool_leave_{k}()")
        elif op.what == "tool_lock":
            out.append(f"  tool_take_{k}()")
            out.append(_set_payload(payloads.tool_only(op.time_s)))
            tool = tools[op.tool]
        elif op.what == "tool_on":
            out.append(f"  {'cup_on' if tool.is_suction else 'jaws_close'}({_text(op.part)})")
            out.append(_set_payload(payloads.gripping(op.part, op.time_s)))
        elif op.what == "tool_off" and tool.is_suction:
            out.append(f"  cup_off({_text(op.part)})")
            out.append(_set_payload(payloads.tool_only(op.time_s)))
        elif op.what == "tool_off":
            out.append(f"  jaws_release({_text(op.part)}, {num(op.width_m * 1e3)})")
            out.append(_set_payload(payloads.tool_only(op.time_s)))
        elif op.what == "open":
            out.append(f"  jaws_open({_text(op.part)}, {num(op.width_m * 1e3)})")
        elif op.what in ("signal", "wait"):
            out.append(f"  handover_{op.what}({_text(found[op.handover].label)})")
        else:
            out.append(f"  textmsg({_text(f'{op.what} {op.part} at {op.time_s:.3f} s')})")
    return out


def _main(
    prog: ArmProgram, found: tuple[Handover, ...], tool: ToolSpec, payloads: ArmPayloads
) -> list[str]:
    first = prog.samples.q[0]
    out = [
        "  # untimed move to the plan's first pose, then start with the other arm",
        f"  movej({_list(first)}, a={num(START_ACCEL_RAD_S2)}, v={num(START_SPEED_RAD_S)})",
    ]
    if not tool.is_suction:
        out += ["  rq_activate_and_wait()", "  rq_open_and_wait()"]
    for op in prog.ops:
        if isinstance(op, Run):
            out.append(f"  piece_{op.piece}({op.n0}, {op.n1})")
        elif op.what == "tool_off" and not tool.is_suction:
            out.append(f"  tool_off({_text(op.part)}, {num(op.width_m * 1e3)})")
            out.append(_set_payload(payloads.tool_only(op.time_s)))
        elif op.what == "open":
            out.append(f"  jaws_open({_text(op.part)}, {num(op.width_m * 1e3)})")
        elif op.what in ("tool_on", "tool_off"):
            out.append(f"  {op.what}({_text(op.part)})")
            held = op.what == "tool_on"
            now = payloads.gripping(op.part, op.time_s) if held else payloads.tool_only(op.time_s)
            out.append(_set_payload(now))
        elif op.what in ("signal", "wait"):
            out.append(f"  handover_{op.what}({_text(found[op.handover].label)})")
        else:
            out.append(f"  textmsg({_text(f'{op.what} {op.part} at {op.time_s:.3f} s')})")
    return out


def urscript_program(
    source: PlanSource,
    prog: ArmProgram,
    found: tuple[Handover, ...],
    io: ArmIO,
    clearance: tuple[float, str],
    payloads: ArmPayloads,
) -> str:
    """The text of one arm's program (see the module docstring); ``payloads``: what the
    arm carries at each tool event, for ``set_payload``."""
    arm, samples = prog.arm, prog.samples
    tool = source.tools[arm]
    lines = _header(source, arm, prog, io, clearance)
    lines += [
        f"def furniplan_{_ident(source.name)}_{_ident(arm)}():",
        f"  global RATE = {num(samples.rate_hz)}",
        f"  global DT = {num(1.0 / samples.rate_hz)}",
        "  global SPEED = 1.0",
        f"  global LOOKAHEAD = {num(LOOKAHEAD_S)}",
        f"  global GAIN = {GAIN}",
        f"  global VACUUM_OUT = {io.vacuum_out}",
        f"  global SIGNAL_OUT = {io.signal_out}",
        f"  global ACK_OUT = {io.ack_out}",
        f"  global SIGNAL_IN = {io.signal_in}",
        f"  global ACK_IN = {io.ack_in}",
        f"  set_tcp(p[0, 0, {num(tool.length_m)}, 0, 0, 0])",
        _set_payload(payloads.tool_only(0.0)),
        "  set_standard_digital_out(SIGNAL_OUT, False)",
        "  set_standard_digital_out(ACK_OUT, False)",
    ]
    changing = source.tool_set(arm)
    if changing:
        lines.insert(lines.index("  set_standard_digital_out(SIGNAL_OUT, False)"),
                     f"  global LOCK_OUT = {source.changer_lock_out(arm)}")  # fmt: skip
    if tool.is_suction:
        lines.append("  set_tool_digital_out(VACUUM_OUT, False)")
    if changing:
        first: dict[str, ToolSpec] = {}  # kind → the first tool of that kind
        for spec in changing.values():
            first.setdefault(_kind(spec), spec)
        for kind, spec in first.items():
            lines += _tool_functions(spec, *_CHANGING_NAMES[kind])
        changes = [op for op in prog.ops if isinstance(op, Instant) and op.what == "tool_unlock"]
        lines += _change_routines(changes, changing)
        lines += HANDOVER_FUNCTIONS
    else:
        lines += _tool_functions(tool) + HANDOVER_FUNCTIONS
    for piece in samples.pieces:
        lines += _piece_function(piece)
    if changing:
        lines += _changing_main(prog, found, changing, next(iter(changing)), payloads)
    else:
        lines += _main(prog, found, tool, payloads)
    lines += [
        "  set_standard_digital_out(SIGNAL_OUT, False)",
        "  set_standard_digital_out(ACK_OUT, False)",
    ]
    lines += ['  textmsg("furniplan program done")', "end", ""]
    text = "\n".join(lines)
    if len(text.encode()) > MAX_PROGRAM_BYTES:
        raise ConfigError(
            f"arm {arm}'s program would be {len(text.encode()) / 1e6:.1f} MB, over the "
            f"{MAX_PROGRAM_BYTES / 1e6:.0f} MB furniplan writes for one controller; "
            "export ros2 or csv and stream it from a PC instead"
        )
    return text
