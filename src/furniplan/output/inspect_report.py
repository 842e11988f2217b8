"""What ``furniplan inspect`` shows, as plain data: the terminal tables and ``--json`` both
read it, so a script sees exactly what a user reads."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph


def inspect_dict(assembly: Assembly, contacts: ContactGraph) -> dict[str, Any]:
    """The assembly, its parts, its contacts and the warnings, in millimetres and cm³/cm²
    (to a micrometre: the figures the tables round further).

    parts: name, size_mm (3,), volume_cm3, thickness_mm, flat_faces, file, and
        open_holes: the holes its file's mesh had, each with edges, centre_mm (3,,
        world frame), span_mm and closed ("fan": filled; "hull": its convex surface
        closed by its hull; "shell": the part collides as a shell around it,
        ``geometry/open_mesh.py``).
    contacts: a, b, gap_mm, overlap_mm, area_cm2, normal (3,) (unit, world frame, a to b).
    """
    parts = [
        {
            "name": p.name,
            "size_mm": _mm(p.bounds[1] - p.bounds[0]),
            "volume_cm3": round(p.volume_m3 * 1e6, 3),
            "thickness_mm": round(p.thickness_m * 1e3, 3),
            "flat_faces": len(p.planar_faces),
            "file": Path(p.source).name,
            "open_holes": [
                {
                    "edges": h.edges,
                    "centre_mm": _mm(h.centre),
                    "span_mm": round(h.span_m * 1e3, 3),
                    "closed": h.closed,
                }
                for h in p.holes
            ],
        }
        for p in assembly.parts
    ]
    pairs = [
        {
            "a": c.a,
            "b": c.b,
            "gap_mm": round(c.gap_m * 1e3, 3),
            "overlap_mm": round(c.overlap_m * 1e3, 3),
            "area_cm2": round(c.area_m2 * 1e4, 3),
            "normal": [round(float(x), 6) for x in c.normal],
        }
        for c in contacts.contacts
    ]
    return {
        "assembly": assembly.name,
        "units": assembly.units,
        "size_mm": _mm(assembly.bounds[1] - assembly.bounds[0]),
        "parts": parts,
        "contacts": pairs,
        "connected": contacts.is_connected(assembly.names),
        "warnings": list(assembly.warnings + contacts.warnings),
    }


def print_inspect(console: Console, report: dict[str, Any]) -> None:
    """The report as the terminal's tables (the warnings are printed by the caller)."""
    console.print(
        f"[bold]{escape(report['assembly'])}[/]: {len(report['parts'])} parts, "
        f"units {report['units']}, {_times(report['size_mm'])} mm"
    )
    parts = Table(
        "part", "size (mm)", "volume (cm³)", "thickness (mm)", "flat faces", "holes", "file"
    )
    for p in report["parts"]:
        parts.add_row(
            p["name"],
            _times(p["size_mm"]),
            f"{p['volume_cm3']:.1f}",
            f"{p['thickness_mm']:.1f}",
            str(p["flat_faces"]),
            _holes(p["open_holes"]),
            p["file"],
        )
    console.print(parts)
    table = Table("part", "part", "gap (mm)", "overlap (mm)", "area (cm²)", "normal")
    for c in report["contacts"]:
        table.add_row(
            c["a"],
            c["b"],
            f"{c['gap_mm']:.2f}",
            f"{c['overlap_mm']:.2f}",
            f"{c['area_cm2']:.1f}",
            "(" + ", ".join(f"{x:+.2f}" for x in c["normal"]) + ")",
        )
    console.print(table)
    console.print(
        f"contact graph: {len(report['contacts'])} contacts, connected: {report['connected']}"
    )


def _mm(v) -> list[float]:  # type: ignore[no-untyped-def]
    return [round(float(x) * 1e3, 3) for x in v]


def _times(size_mm: list[float]) -> str:
    return " × ".join(f"{x:.0f}" for x in size_mm)


def _holes(holes: list[dict[str, Any]]) -> str:
    """ "" for a closed mesh; else how many holes were filled and how many left open."""
    filled = sum(h["closed"] == "fan" for h in holes)
    left = [h for h in holes if h["closed"] != "fan"]
    how = left[0]["closed"] if left else ""
    return ", ".join(
        text
        for n, text in ((filled, f"{filled} filled"), (len(left), f"{len(left)} open: {how}"))
        if n
    )
