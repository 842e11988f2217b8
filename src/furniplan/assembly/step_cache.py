"""The step cache: placements kept across attempts by everything they depend on.

The planning is deterministic, so equal inputs give equal placements: a restart
reuses every step it did not change. A step whose only change is where some other
waiting parts are staged is reused too when its motions keep clear of them there.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from furniplan.assembly.context import ArmState, PlanContext
from furniplan.assembly.failures import PlacementFailed
from furniplan.assembly.placement import PlacementResult
from furniplan.motion.joint_path import path_states
from furniplan.robot.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool


def _poses(group: Mapping[str, NDArray[np.float64]]) -> bytes:
    """Named poses as bytes, in name order, closed by a separator."""
    out = [n.encode() + np.asarray(group[n], dtype=float).tobytes() for n in sorted(group)]
    return b"".join(out) + b"/"


_CARRYING = ("lift", "carry", "insert")


def _clear_of(
    ctx: PlanContext,
    res: PlacementResult,
    parts: Mapping[str, NDArray[np.float64]],
    grasp: Grasp,
) -> bool:
    """Whether every motion of a placement (both arms, and the part carried with
    ``grasp``) keeps clear of ``parts`` (name -> T_world_part), checked at the
    motion step (floor and self again too: they were free, and stay so)."""
    if not parts:
        return True
    if any(isinstance(ctx.workcell.tool_of(a), ParallelJawTool) for a in ctx.workcell.arm_names):
        return False  # the fingers' widths along the old motions are not kept: replan
    T_tcp_part = np.asarray(np.linalg.inv(grasp.T_part_tcp), dtype=np.float64)
    with ctx.stats.timed("recheck"):
        for seg in res.segments:
            carried = (seg.part, T_tcp_part) if seg.kind in _CARRYING and seg.part else None
            scene = ctx.scene(seg.arm, None, parts, phase="recheck", carried=carried,
                              carried_free=carried is not None)  # fmt: skip
            extra = 0.0 if carried is None else ctx.part_reach_m(seg.part or "", T_tcp_part)
            states = path_states(seg.q, ctx.resolution_rad(seg.arm, extra))
            if scene.first_invalid(np.vstack([seg.q[:1], states])) >= 0:
                return False
    return True


class StepCache:
    """Placements (or their failures) by step key; and successful ones by the step
    without the poses of the other waiting parts, with those poses."""

    def __init__(self) -> None:
        self._results: dict[bytes, PlacementResult | PlacementFailed] = {}
        self._moved: dict[bytes, tuple[dict[str, NDArray[np.float64]], PlacementResult]] = {}

    @staticmethod
    def keys(
        index: int,
        name: str,
        arm: str,
        grasp: Grasp,
        states: Mapping[str, ArmState],
        placed: Mapping[str, NDArray[np.float64]],
        waiting: Mapping[str, NDArray[np.float64]],
        t: float,
        next_part: str | None,
        next_arm: str | None,
        regrasp: bool,
    ) -> tuple[bytes, bytes]:
        """The step's key, and its key without where the waiting parts are (but which).

        A key holds everything a placement depends on: equal keys give equal placements
        (the planning is deterministic), so a restart reuses the steps it did not change.
        """
        head = [f"{index}|{name}|{arm}|{next_part}|{regrasp}|{t!r}|".encode()]
        head.append(np.asarray(grasp.T_part_tcp, dtype=float).tobytes())
        for a in sorted(states):
            st = states[a]
            head.append(a.encode() + st.q.tobytes())
            if st.holding is not None:
                head.append(st.holding[0].encode() + np.asarray(st.holding[1], float).tobytes())
        head.append(_poses(placed))
        # The next arm: this arm holds where it can come in.
        after = b"" if next_part is None else str(next_arm).encode()
        key = b"".join([*head, _poses(waiting), after])
        loose = b"".join([*head, _poses({}), after, "|".join(sorted(waiting)).encode()])
        return key, loose

    def get(
        self,
        ctx: PlanContext,
        keys: tuple[bytes, bytes],
        name: str,
        grasp: Grasp,
        waiting: Mapping[str, NDArray[np.float64]],
    ) -> PlacementResult | PlacementFailed | None:
        """The known answer for the step (placing ``name`` with ``grasp``), or None."""
        key, loose = keys
        res = self._results.get(key)
        if res is None and loose in self._moved:
            # The same step with some other waiting parts staged elsewhere: reuse it
            # if its motions keep clear of them where they are now.
            old_waiting, old_res = self._moved[loose]
            moved = {n: T for n, T in waiting.items() if not np.array_equal(T, old_waiting[n])}
            if name not in moved and _clear_of(ctx, old_res, moved, grasp):
                res = self._results[key] = old_res
        return res

    def put(
        self,
        keys: tuple[bytes, bytes],
        waiting: Mapping[str, NDArray[np.float64]],
        res: PlacementResult | PlacementFailed,
    ) -> None:
        key, loose = keys
        self._results[key] = res
        if isinstance(res, PlacementResult):
            self._moved[loose] = (dict(waiting), res)
