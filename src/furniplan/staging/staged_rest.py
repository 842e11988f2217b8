"""How a staged part rests for its grasp: on the bare floor (``resting.py``), or in
a staging rack when the floor would hold it only balanced (``rack.py``); the
answers remembered per grasp, as the grasp table, the reach test, the grasps'
ranking and each attempt's staging ask again of the same grasp."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import NoPlanPossible
from furniplan.geometry.id_memo import IdMemo
from furniplan.geometry.part import Part
from furniplan.grasps.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool, VacuumTool
from furniplan.staging.rack import Rack, rack_corners, rack_rest, staged_rack
from furniplan.staging.resting import NeedsFixture, tool_resting_rotation
from furniplan.staging.staging_limits import StagingLimits


def resting_rotation(
    part: Part,
    grasp: Grasp,
    limits: StagingLimits = StagingLimits(),  # noqa: B008 - frozen, safe as a default
    margin_m: float = 0.005,
) -> NDArray[np.float64]:
    """(3, 3) rotation of the part frame that lays the part on the floor for ``grasp``.

    A suction grasp points its tool axis straight down (−z) when the part then
    rests with its centre of mass ``margin_m`` inside what lies beneath; else the
    part lies on another stable flat side, the cup (``limits.cup``, default the
    30 mm one) tilted square to its face. Parallel jaws (``limits.jaws``) may
    likewise lie on another flat side, the approach tilted. See
    ``resting.tool_resting_rotation``; raises ``NoPlanPossible`` when no rest
    stands (tilted ``limits.min_tip_deg`` before it falls) with the tool
    ``limits.tip_clearance_m`` clear of the floor. A part the floor holds only
    balanced waits standing in a rack (``rack.py``) when one keeps it steady.
    Remembered: the grasp table, the reach test, the grasps' ranking and each
    attempt's staging ask again of the same grasp.
    """
    pose = grasp.T_part_tcp.tobytes()
    key = (part.name, pose, grasp.face_index, grasp.width_m, margin_m, repr(limits))
    known = _RESTING.get(key, (part.mesh,))
    if known is None:
        known = _resting_or_why(part, grasp, limits, margin_m)
        _RESTING.put(key, (part.mesh,), known)
    R, reason, tip = known
    if R is not None:
        return R
    if tip is None:
        raise NoPlanPossible(reason, part=part.name)
    raise NeedsFixture(reason, part.name, tip)


# resting_rotation's answers: the rotation, or why none and the tipping angle when a
# fixture would do (None: no pose the tool picks it from).
_RESTING: IdMemo[tuple[NDArray[np.float64] | None, str, float | None]] = IdMemo(8192)


def _resting_or_why(
    part: Part, grasp: Grasp, limits: StagingLimits, margin_m: float
) -> tuple[NDArray[np.float64] | None, str, float | None]:
    try:
        return _resting(part, grasp, limits, margin_m), "", None
    except NeedsFixture as err:
        return None, err.reason, err.tip_deg
    except NoPlanPossible as err:
        return None, err.reason, None


def _resting(
    part: Part, grasp: Grasp, limits: StagingLimits, margin_m: float
) -> NDArray[np.float64]:
    tool = _tool(grasp, limits)
    try:
        return tool_resting_rotation(
            part,
            grasp,
            tool,
            margin_m=margin_m,
            clearance_m=limits.tip_clearance_m,
            min_tip_deg=limits.min_tip_deg,
        )
    except NeedsFixture as err:
        if not limits.racks:
            raise
        # Balanced on the bare floor only: a rack of two walls may keep it standing.
        found = rack_rest(part, grasp, tool, limits.min_tip_deg, limits.tip_clearance_m)
        if isinstance(found, str):
            why = f"{err.reason}; nor in a rack: {found}"
            raise NeedsFixture(why, part.name, err.tip_deg) from None
        return found[0]


def part_rack(
    part: Part, grasp: Grasp, R: NDArray[np.float64], limits: StagingLimits
) -> Rack | None:
    """The rack ``part`` waits in, turned by ``R`` (3, 3) for ``grasp`` (``rack.
    staged_rack``), or None when it stands on the bare floor."""
    tol = (limits.min_tip_deg, limits.tip_clearance_m)
    return staged_rack(part, R, grasp, _tool(grasp, limits), tol)


def _tool(grasp: Grasp, limits: StagingLimits) -> ParallelJawTool | VacuumTool:
    """The tool that picks the part with ``grasp``: the jaws for a parallel grasp."""
    if limits.jaws is not None and grasp.face_index < 0:
        return limits.jaws
    return VacuumTool() if limits.cup is None else limits.cup


def lying_vertices(
    part: Part, grasp: Grasp, R: NDArray[np.float64], limits: StagingLimits
) -> NDArray[np.float64]:
    """(n, 3) the part's vertices turned by ``R``, and the corners of its rack's walls
    if it waits in one (part frame turned: its footprint takes the rack in)."""
    lying = part.mesh.vertices @ R.T
    rack = part_rack(part, grasp, R, limits)
    if rack is None:
        return lying
    return np.vstack([lying, rack_corners(rack) + [0.0, 0.0, float(lying[:, 2].min())]])
