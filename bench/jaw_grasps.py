"""Benchmark of the jaw grasp search on real parts: this tree against a baseline.

For each part (rods, tubes, rails and panels of the IKEA dev set that the
2F-85 grips), the seconds of the pose-free grasp search
(``jaw_search.intrinsic_grasps``, its first rounds, as the planner runs it)
and the grasp frames it keeps, with this tree's code and with the baseline's
(``--baseline SRC``: the ``src`` folder of another furniplan tree, e.g.
``git archive main src | tar -x -C /tmp/main`` then ``--baseline /tmp/main/src``),
each in a subprocess of its own, the two alternating part by part in the same
run. ``ratio`` is this tree's time over the baseline's.

Run: ``.venv/bin/python bench/jaw_grasps.py --baseline SRC [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "ikea-dev"
PARTS = (
    ("chair_agne_0010", "1_part1"),  # a ring of a 20-facet 12.6 mm rod
    ("table_dockstra_0279", "1_part1"),  # a 16-sided tube tapering 1.9° a side
    ("desk_fredrik_0430", "0_part0"),  # a rail with a roof-shaped back
    ("bench_bjoderna_0208", "0_part0"),
    ("tvunit_lack_0829", "1_part1"),
    ("table_liden_0920", "2_part2"),
)
WORKER = """
import json, sys, time
from furniplan.blueprint import load_assembly
from furniplan.robot.jaw_friction import Friction
from furniplan.robot.jaw_search import intrinsic_grasps
from furniplan.robot.tool import ROBOTIQ_2F85
folder, name, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
part = load_assembly(folder, units="m").part(name)
best, frames = float("inf"), 0
for _ in range(repeat):
    t = time.perf_counter()
    found = intrinsic_grasps(part, ROBOTIQ_2F85, Friction(), 0, 600, 12, 0.95, 40)
    best, frames = min(best, time.perf_counter() - t), len(found.frames)
print(json.dumps({"s": best, "frames": frames}))
"""


def _run(src: Path, folder: Path, name: str, repeat: int) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run(
        [sys.executable, "-c", WORKER, str(folder), name, str(repeat)],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="SRC", required=True, type=Path)
    parser.add_argument("--repeat", type=int, default=2, help="searches per part (best kept)")
    args = parser.parse_args()
    if not DATA.is_dir():
        sys.exit(f"{DATA} is absent")
    print(f"{'part':40} {'this s':>8} {'frames':>7} {'base s':>8} {'frames':>7} {'ratio':>6}")
    for model, name in PARTS:
        here = _run(ROOT / "src", DATA / model, name, args.repeat)
        base = _run(args.baseline, DATA / model, name, args.repeat)
        print(
            f"{model + '/' + name:40} {here['s']:8.2f} {here['frames']:7d} "
            f"{base['s']:8.2f} {base['frames']:7d} {here['s'] / base['s']:6.2f}"
        )


if __name__ == "__main__":
    main()
