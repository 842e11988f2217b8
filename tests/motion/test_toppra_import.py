"""TOPP-RA is loaded without matplotlib (``motion.toppra_import``), which its plotting
helpers still find when they are used."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"


def test_the_timing_loads_toppra_but_not_matplotlib_which_toppra_finds_when_asked():
    probe = (
        "import sys\n"
        "import furniplan.motion.timing\n"
        "assert 'toppra.algorithm' in sys.modules and 'toppra.constraint' in sys.modules\n"
        "assert not {'matplotlib', 'matplotlib.pyplot'} & set(sys.modules), 'loaded'\n"
        "import toppra.algorithm.algorithm as a\n"
        "import matplotlib\n"
        "matplotlib.use('Agg')\n"
        "import matplotlib.pyplot as plt\n"
        "assert a.plt.plot is plt.plot\n"
    )
    env = {**os.environ, "PYTHONPATH": str(SRC), "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       env=env, timeout=300, check=False)  # fmt: skip
    assert r.returncode == 0, r.stderr
