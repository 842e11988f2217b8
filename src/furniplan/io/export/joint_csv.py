"""The timed joint CSV: one file per arm, one row per sample.

Columns: ``time_s``, the six UR joint names (radians, controller order and
convention), ``tool_on`` (1 while the suction / gripper holds), ``held_part``
(the part on the tool, empty when none). Numbers are written in full so that
reading them back gives the sampled values exactly.
"""

from __future__ import annotations

import io

from furniplan.io.export.sampler import UR_JOINTS, ArmSamples

COLUMNS = ("time_s", *UR_JOINTS, "tool_on", "held_part")


def csv_text(samples: ArmSamples) -> str:
    out = io.StringIO()
    out.write(",".join(COLUMNS) + "\n")
    for t, q, on, part in zip(samples.times, samples.q, samples.tool_on, samples.held, strict=True):
        values = ",".join(repr(float(v)) for v in q)
        out.write(f"{float(t)!r},{values},{int(on)},{part}\n")
    return out.getvalue()
