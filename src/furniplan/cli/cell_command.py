"""``furniplan cell check FILE``: read and check a cell file, say what it holds and
draw it (a PNG of the cell with no parts); ``furniplan cell suggest BLUEPRINT --arm
MODEL``: base poses for two arms of that model that reach the furniture
(``cell/suggest.py``), printed and written as a cell file (``cli/suggest_command.py``)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from furniplan.cli import option_types as opt
from furniplan.cli.exit_codes import ExitCode


def add_cell_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "cell", help="check and draw a cell file (--cell FILE), or suggest one for furniture"
    )
    csub = p.add_subparsers(dest="cell_command", required=True, metavar="ACTION")
    c = csub.add_parser("check", help="check a cell file and draw the cell as a PNG")
    c.add_argument("file", type=opt.cell_file, help="the cell file (YAML or JSON)")
    c.add_argument("--out", type=Path, help="the PNG to write (default: FILE's name, .png, here)")
    from furniplan.cli.suggest_command import add_suggest_parser

    add_suggest_parser(csub)


def cell_command(args: argparse.Namespace, console: Console) -> int:
    if args.cell_command == "suggest":
        from furniplan.cli.suggest_command import suggest_command

        return suggest_command(args, console)
    from furniplan.cell import load_cell
    from furniplan.output.cell_figure import write_cell_png

    cell = load_cell(args.file)  # a CellFileError names the file and the field
    console.print(f"cell file {escape(str(args.file))}: OK, cell {escape(cell.name)!r}")
    for a in cell.arm_names:
        T, model = cell.mount(a).T_world_base, cell.model_of(a)
        yaw = round(math.degrees(math.atan2(T[1, 0], T[0, 0])), 6) + 0.0
        offer = cell.offer_of(a)
        tools = "the default offer" if offer is None else ", ".join(offer)
        console.print(
            f"  arm {a}: {model.name.upper()} at ({T[0, 3]:.3f}, {T[1, 3]:.3f}, {T[2, 3]:.3f}) m, "
            f"yaw {yaw:.1f}°, payload {cell.payload_of(a):g} kg, reach "
            f"{cell.tcp_reach_of(a):.2f} m; tools: {escape(tools)}"
        )
        if not model.has_maker_speeds:
            speeds = ", ".join(f"{math.degrees(v):g}" for v in model.max_speed_rad_s)
            accels = ", ".join(f"{math.degrees(v):g}" for v in model.max_accel_rad_s2)
            tip = model.max_tool_speed_m_s
            console.print(
                f"    limits: joint speeds {speeds} deg/s; accelerations {accels} deg/s²"
                + ("" if tip is None else f"; tool tip {tip:g} m/s")
            )
        changer = cell.changer_of(a)
        if changer is not None:
            x, y, z = changer.T_world_dock[:3, 3]
            console.print(
                f"    tool changer: docks at ({x:.3f}, {y:.3f}, {z:.3f}) m, "
                f"{changer.change_s:g} s a change; on its stand: {escape(', '.join(changer.tools))}"
            )
    surface = cell.surface
    if surface.outline is None:
        console.print("  surface: the floor")
    else:
        x0, y0, x1, y1 = surface.outline
        console.print(
            f"  surface: a table {surface.table_height_m:g} m high, x {x0:g}..{x1:g}, "
            f"y {y0:g}..{y1:g} m"
        )
    console.print(
        f"  staging regions: {len(cell.staging) or 'anywhere on the surface'}; "
        f"obstacles: {len(cell.obstacles) + len(cell.meshes)}"
    )
    for m in cell.meshes:
        console.print(
            f"    mesh {escape(m.name)!r}: {len(m.faces)} triangles, the planner goes round "
            f"{len(m.cover)} box{'es' if len(m.cover) > 1 else ''} covering it"
        )
    if cell.changers:
        from furniplan.cell.dock_routes import dock_routes

        source = f"cell file {args.file}"
        for route in dock_routes(cell, source):  # a CellFileError names the field
            console.print(
                f"  arm {route.arm} reaches its dock with {escape(route.tool)}: "
                f"{route.duration_s:.1f} s from rest, {len(route.q)} waypoints, collision-free"
            )
    out = args.out if args.out is not None else Path(Path(args.file).stem + ".png")
    write_cell_png(cell, out)
    console.print(f"wrote {escape(str(out))}")
    return ExitCode.OK
