"""Benchmark of the jaw grasp search on real parts: this tree against a baseline.

For each part of ``tests/jaw_cases.py`` (rods, tubes, rails and panels of the
IKEA dev set), the seconds of the searches the planner makes of it with the
2F-85 and the 2F-140 (the part alone far above the floor; the assembly as
loaded, every other part present; its second resting pose, half of them
present: ``jaw_cases.searches``, best of ``--repeat``) and the grasps they
find, with this tree's code and with the baseline's (``--baseline SRC``: the
``src`` folder of another furniplan tree, e.g. ``git worktree add /tmp/base
REV`` then ``--baseline /tmp/base/src``), each in a subprocess of its own, the
two alternating part by part in the same run. ``ratio`` is this tree's time
over the baseline's; ``same`` says whether both found the same grasps.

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
TESTS = ROOT / "tests"
sys.path.insert(0, str(TESTS))
from jaw_cases import IKEA, PARTS  # noqa: E402 - the parts the tests compare

WORKER = """
import hashlib, json, sys, time
sys.path.insert(0, sys.argv[1])
from jaw_cases import TOOLS, searches
model, name, repeat = sys.argv[2], sys.argv[3], int(sys.argv[4])
best, found = float("inf"), {}
for _ in range(repeat):  # each loads the model afresh: nothing is remembered between
    t = time.perf_counter()
    found = {tool: searches(model, name, tool) for tool in TOOLS}
    best = min(best, time.perf_counter() - t)
digest = hashlib.sha256()
for tool in sorted(found):
    for k in sorted(found[tool]):
        digest.update(k.encode() + found[tool][k].tobytes())
grasps = sum(len(v) for f in found.values() for k, v in f.items() if k.endswith("/width"))
print(json.dumps({"s": best, "grasps": grasps, "digest": digest.hexdigest()}))
"""


def _run(src: Path, model: str, name: str, repeat: int) -> dict[str, object]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run(
        [sys.executable, "-c", WORKER, str(TESTS), model, name, str(repeat)],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="SRC", required=True, type=Path)
    parser.add_argument("--repeat", type=int, default=1, help="runs per part (best kept)")
    args = parser.parse_args()
    if not IKEA.is_dir():
        sys.exit(f"{IKEA} is absent")
    print(f"{'part':32} {'this s':>8} {'base s':>8} {'ratio':>6} {'grasps':>7} same")
    total = [0.0, 0.0]
    for model, name in PARTS:
        here = _run(ROOT / "src", model, name, args.repeat)
        base = _run(args.baseline, model, name, args.repeat)
        total[0] += float(here["s"])  # type: ignore[arg-type]
        total[1] += float(base["s"])  # type: ignore[arg-type]
        same = "yes" if here["digest"] == base["digest"] else "NO"
        print(f"{model[:20] + '/' + name:32} {here['s']:8.2f} {base['s']:8.2f} "
              f"{float(here['s']) / float(base['s']):6.2f} {here['grasps']:7d} {same}")  # type: ignore[arg-type]  # fmt: skip
    print(f"{'all':32} {total[0]:8.2f} {total[1]:8.2f} {total[0] / total[1]:6.2f}")


if __name__ == "__main__":
    main()
