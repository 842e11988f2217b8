"""``python -m furniplan.warm``: fill the caches a first plan would otherwise fill.

numba compiles each kernel (``@njit(cache=True)``) for the argument types it is
first called with, and keeps the machine code on disk beside its module; that
compilation took about a minute of a user's first plan on two cores. The
install (the Makefile's) runs this module once, so the first plan loads the
kernels instead, and the install's time includes the compiling. numba's
ahead-of-time compiler is deprecated, so the kernels are compiled the way
planning calls them: by planning a generated box with both arms and writing
its files (which also builds matplotlib's font cache). It then compiles the
bytecode of every furniplan module, which an interpreter told to write none
(``PYTHONDONTWRITEBYTECODE``) would otherwise compile again at every command.
Nothing the warm-up plans is kept.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from furniplan.errors import FurniplanError


def warm() -> str:
    """Plan and write a generated box in a temporary folder; what it did, in a line."""
    from furniplan.io.plan_outputs import write_outputs
    from furniplan.models import write_model
    from furniplan.pipeline import plan_path

    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="furniplan-warm-") as tmp:
        folder = Path(tmp) / "box"
        write_model("box", folder)
        try:
            outcome = plan_path(folder, units="mm")
            write_outputs(outcome.plan, outcome.assembly, Path(tmp) / "out")
        except FurniplanError as err:  # the kernels it reached are cached all the same
            return f"warm-up plan refused after {time.monotonic() - t0:.0f} s: {err}"
        # A refusal's kernel, which the box's plan does not reach.
        from furniplan.grasps import face_region, widest_disc_m

        widest_disc_m(face_region(outcome.assembly.parts[0], 0, 0.0))
    compile_modules()
    return f"compiled and cached the planning kernels in {time.monotonic() - t0:.0f} s"


def compile_modules() -> bool:
    """Write the bytecode of furniplan's modules beside them (``__pycache__``); whether
    every one was written (a read-only install keeps what it has)."""
    import compileall

    try:  # this module lies at the package's top
        return bool(compileall.compile_dir(Path(__file__).resolve().parent, quiet=2))
    except OSError:
        return False


def main() -> int:
    print(f"furniplan: {warm()}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
