"""The timed joint CSV: one file per arm, one row per sample.

Columns: ``time_s``, the six UR joint names (radians, controller order and
convention), ``tool_on`` (1 while the suction / gripper holds), ``held_part``
(the part on the tool, empty when none), ``tool`` (the spec of the tool on the
arm: ``suction:30``, ``2f85``; it changes on the first sample after a tool change
ends). Numbers are written in full so that
reading them back gives the sampled values exactly.
"""

from __future__ import annotations

import io

from furniplan.io.export.sampler import UR_JOINTS, ArmSamples

COLUMNS = ("time_s", *UR_JOINTS, "tool_on", "held_part", "tool")


def csv_text(samples: ArmSamples) -> str:
    out = io.StringIO()
    out.write(",".join(COLUMNS) + "\n")
    rows = zip(samples.times, samples.q, samples.tool_on, samples.held, samples.tool, strict=True)
    for t, q, on, part, tool in rows:
        values = ",".join(repr(float(v)) for v in q)
        out.write(f"{float(t)!r},{values},{int(on)},{part},{tool}\n")
    return out.getvalue()
