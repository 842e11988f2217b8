"""Jaw grasp searches on real parts, as the planner runs them, for comparing two
versions of the search: the grasps each finds must be the same.

Per part and gripper, three searches in a fixed order (the search keeps what it
found of a part's own shape between them, as in a plan): the part alone far
above the floor (``check_graspable``); the assembly as loaded with every other
part present (every grasp the first rounds find is blocked, so further rounds
are searched); the assembly on its second resting pose with the first half of
the parts present. Each gives its grasps (frames, widths, scores, best first)
or, when it finds none, the reason and whether it is proven.

Written from one version with ``python tests/jaw_cases.py OUT.npz`` (for the
file ``tests/data/jaw_grasps.npz``: the code before the search was vectorised);
``test_jaw_same_grasps.py`` compares this version's with it.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from furniplan.blueprint import load_assembly
from furniplan.geometry import Assembly
from furniplan.grasps import antipodal_candidates, explain_no_antipodal_proof
from furniplan.robot import ROBOTIQ_2F85, ROBOTIQ_2F140
from furniplan.sequence import resting_poses

IKEA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "ikea-dev"
PARTS = (
    ("chair_agne_0010", "1_part1"),  # a ring of a 20-facet 12.6 mm rod
    ("table_dockstra_0279", "1_part1"),  # a 16-sided tube tapering 1.9° a side
    ("desk_fredrik_0430", "0_part0"),  # a rail with a roof-shaped back
    ("bench_bjoderna_0208", "0_part0"),
    ("tvunit_lack_0829", "1_part1"),
    ("table_liden_0920", "2_part2"),
    ("cabinet_akurum_0011", "0_part0"),
)
# shelf_lillagen_0927's panel 2_part2 (many rounds of pairs) was a case too; its small
# holes are now closed at load, so the file's record of it is of another mesh.
TOOLS = {"2f85": ROBOTIQ_2F85, "2f140": ROBOTIQ_2F140}
SCENES = ("alone", "assembled", "half")


def _scenes(assembly: Assembly, name: str) -> list[tuple[str, Assembly, tuple[str, ...] | None]]:
    part = assembly.part(name)
    T = part.T_world_part.copy()
    T[2, 3] += 10.0
    solo = Assembly(assembly.name, assembly.source, (replace(part, T_world_part=T),), np.eye(4),
                    assembly.units)  # fmt: skip
    turned = assembly.transformed(resting_poses(assembly)[1])
    names = sorted(p.name for p in assembly.parts if p.name != name)
    return [
        ("alone", solo, ()),
        ("assembled", assembly, None),
        ("half", turned, tuple(names[: len(names) // 2])),
    ]


def searches(model: str, name: str, tool: str) -> dict[str, np.ndarray]:
    """Every search of ``name`` in ``model`` with ``tool``, as arrays keyed by scene."""
    assembly = load_assembly(IKEA / model, units="m")
    jaws = TOOLS[tool]
    out: dict[str, np.ndarray] = {}
    for scene, where, present in _scenes(assembly, name):
        part = where.part(name)
        found = antipodal_candidates(part, where, jaws, present=present)
        out[f"{scene}/T"] = np.array([c.grasp.T_part_tcp for c in found]).reshape(-1, 4, 4)
        out[f"{scene}/width"] = np.array([c.grasp.width_m for c in found])
        out[f"{scene}/score"] = np.array([c.score for c in found])
        why, proven = ("", False) if found else explain_no_antipodal_proof(
            part, where, jaws, present=present
        )  # fmt: skip
        out[f"{scene}/why"] = np.array(why)
        out[f"{scene}/proven"] = np.array(proven)
    return out


def key(model: str, name: str, tool: str) -> str:
    return f"{model}/{name}/{tool}"


def main() -> None:
    arrays: dict[str, np.ndarray] = {}
    for model, name in PARTS:
        for tool in TOOLS:
            for k, v in searches(model, name, tool).items():
                arrays[f"{key(model, name, tool)}/{k}"] = v
            print(key(model, name, tool), flush=True)
    np.savez_compressed(sys.argv[1], **arrays)


if __name__ == "__main__":
    main()
