"""The step cache: placements kept across attempts by everything they depend on.

The planning is deterministic, so equal inputs give equal placements: a restart
reuses every step it did not change. A step whose only change is where some other
waiting parts are staged is reused too when its motions keep clear of them there.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from furniplan.motion.joint_path import path_states
from furniplan.robot.tool import ParallelJawTool
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.failures import PlacementFailed
from furniplan.two_arm.placement import PlacementResult
from furniplan.two_arm.scene import Held, Layout
from furniplan.two_arm.step_input import StepInput


def _poses(group: Mapping[str, NDArray[np.float64]]) -> bytes:
    """Named poses as bytes, in name order, closed by a separator."""
    out = [n.encode() + np.asarray(group[n], dtype=float).tobytes() for n in sorted(group)]
    return b"".join(out) + b"/"


_CARRYING = ("lift", "carry", "insert")


def _clear_of(
    motion: ArmMotion,
    res: PlacementResult,
    parts: Mapping[str, NDArray[np.float64]],
    step: StepInput,
) -> bool:
    """Whether every motion of a placement (both arms, and the part carried with the
    step's grasp) keeps clear of ``parts`` (name -> T_world_part), checked at the
    motion step (floor and self again too: they were free, and stay so)."""
    if not parts:
        return True
    wc = motion.problem.workcell
    if any(isinstance(wc.tool_of(a), ParallelJawTool) for a in wc.arm_names):
        return False  # the fingers' widths along the old motions are not kept: replan
    T_tcp_part = np.asarray(np.linalg.inv(step.grasp.T_part_tcp), dtype=np.float64)
    with motion.stats.timed("recheck"):
        for seg in res.segments:
            held = None
            if seg.kind in _CARRYING and seg.part:
                held = Held(seg.part, T_tcp_part, free=True)
            scene = motion.scene(seg.arm, Layout(None, parts, held=held), "recheck")
            extra = 0.0 if held is None else motion.problem.part_reach_m(held.part, T_tcp_part)
            states = path_states(seg.q, motion.resolution_rad(seg.arm, extra))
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
    def keys(step: StepInput) -> tuple[bytes, bytes]:
        """The step's key, and its key without where the waiting parts are (but which).

        A key holds everything a placement depends on: equal keys give equal placements
        (the planning is deterministic), so a restart reuses the steps it did not change.
        """
        head = [
            f"{step.index}|{step.part}|{step.arm}|{step.next_part}|{step.regrasp}|"
            f"{step.t0!r}|".encode()
        ]
        head.append(np.asarray(step.grasp.T_part_tcp, dtype=float).tobytes())
        for a in sorted(step.states):
            st = step.states[a]
            head.append(a.encode() + st.q.tobytes())
            if st.holding is not None:
                head.append(st.holding[0].encode() + np.asarray(st.holding[1], float).tobytes())
        head.append(_poses(step.placed))
        # The next arm: this arm holds where it can come in.
        next_arm = None if step.next_arm is None else step.next_arm.arm
        after = b"" if step.next_part is None else str(next_arm).encode()
        key = b"".join([*head, _poses(step.waiting), after])
        loose = b"".join([*head, _poses({}), after, "|".join(sorted(step.waiting)).encode()])
        return key, loose

    def get(
        self, motion: ArmMotion, keys: tuple[bytes, bytes], step: StepInput
    ) -> PlacementResult | PlacementFailed | None:
        """The known answer for the step, or None."""
        key, loose = keys
        res = self._results.get(key)
        if res is None and loose in self._moved:
            # The same step with some other waiting parts staged elsewhere: reuse it
            # if its motions keep clear of them where they are now.
            old_waiting, old_res = self._moved[loose]
            waiting = step.waiting
            moved = {n: T for n, T in waiting.items() if not np.array_equal(T, old_waiting[n])}
            if step.part not in moved and _clear_of(motion, old_res, moved, step):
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
