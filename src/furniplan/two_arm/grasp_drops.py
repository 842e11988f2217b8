"""Which of a part's grasps an arm can use, and in words why the others are not.

An arm can use a grasp when it has inverse kinematics all along the part's
finishing path (sampled), a configuration free of the floor, itself and the
parts placed before both at the final pose and where the path starts, and a
place for the part to wait with that grasp face up. When every grasp fails,
the step's reason counts what removed them, with the numbers behind the
commonest cause (how high the cup is above the floor, how far the flange is
from the shoulder, which parts are in the way).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan.grasps.grasp import Grasp
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.kinematics import ArmKinematics

_WHERE = ("at its final pose", "where its finishing path starts")


@dataclass(frozen=True)
class ArmAtPart:
    """One arm and the part it would hold, for the usability test.

    poses: (k, 4, 4) part poses sampled along the finishing path, poses[0] where
        it starts and poses[-1] the final pose.
    placed: (name, coal geometry, T_world_part) of the parts placed before.
    carried: the coal geometry of the part itself.
    staging_problem: why the part cannot wait for this arm with a grasp, or None.
    coll_for_grip: the arm's model with its tool holding a part that wide (the
        jaws' fingers); ``coll`` is used when not given.
    memo: ``free_at``'s answers, kept by content (``key``: the arm, its tool and the
        part, each answer also by the grasp, the part's pose and the obstacles' names
        and poses), so every order of the same plan asks once; None: not kept.
    """

    kin: ArmKinematics
    coll: ArmCollisionModel
    poses: NDArray[np.float64]
    placed: Sequence[tuple[str, object, NDArray[np.float64]]]
    carried: object
    staging_problem: Callable[[Grasp], str | None]
    floor_z: float
    shoulder: NDArray[np.float64]
    tool_length_m: float
    coll_for_grip: Callable[[float], ArmCollisionModel] | None = None
    memo: dict[bytes, bool] | None = None
    key: bytes = b""

    def model(self, grasp: Grasp) -> ArmCollisionModel:
        """The arm's collision model with its tool as it holds ``grasp``."""
        return self.coll if self.coll_for_grip is None else self.coll_for_grip(grasp.width_m)

    def free_at(
        self,
        T_part: NDArray[np.float64],
        grasp: Grasp,
        obstacles: list,
        names: Sequence[str] | None = None,
    ) -> bool:
        """Whether some IK branch holds the part at ``T_part`` free of ``obstacles``
        ((geometry, T_world) pairs; ``names``: the part each is, for ``memo``)."""
        if self.memo is None or names is None:
            return self._free_at(T_part, grasp, obstacles)
        key = (
            self.key + T_part.tobytes() + grasp.T_part_tcp.tobytes() + repr(grasp.width_m).encode()
        )
        key += repr(tuple(names)).encode() + b"".join(T.tobytes() for _, T in obstacles)
        known = self.memo.get(key)
        if known is None:
            known = self.memo[key] = self._free_at(T_part, grasp, obstacles)
        return known

    def _free_at(self, T_part: NDArray[np.float64], grasp: Grasp, obstacles: list) -> bool:
        carried = [(self.carried, T_part)]
        coll = self.model(grasp)
        return any(
            not coll.in_collision(s.q, meshes=obstacles, carried=carried)
            for s in self.kin.ik(T_part @ grasp.T_part_tcp)
        )


@dataclass
class Drops:
    """What removed the grasps of one part for one arm."""

    causes: Counter[tuple[str, str]] = field(default_factory=Counter)  # (kind, where)
    floor_heights_m: list[float] = field(default_factory=list)
    flange_m: list[float] = field(default_factory=list)
    axis_m: list[float] = field(default_factory=list)
    parts_hit: Counter[str] = field(default_factory=Counter)
    staging: list[str] = field(default_factory=list)
    cup_need_n: list[float] = field(default_factory=list)

    def text(self, name: str, who: str) -> str:
        """Why no grasp of part ``name`` works for ``who`` ("arm A", "either arm")."""
        total = sum(self.causes.values())
        parts = [f"{n} {self._detail(*cause)}" for cause, n in self.causes.most_common()]
        return f"none of the {total} grasps of part {name!r} works for {who}: " + "; ".join(parts)

    def _detail(self, kind: str, where: str) -> str:
        if kind == "reach":
            return (
                f"have no inverse-kinematics solution {where} (the flange "
                f"{_span(self.flange_m)} m from the shoulder, {_span(self.axis_m)} m from "
                "the base's axis)"
            )
        if kind == "floor":
            return (
                f"put the arm into the floor {where} (the TCP at most "
                f"{max(self.floor_heights_m) * 1e3:.0f} mm above it)"
            )
        if kind == "self":
            return f"fold the arm into itself {where}"
        if kind == "parts":
            hit = ", ".join(n for n, _ in self.parts_hit.most_common())
            return f"put the arm into {hit or 'the parts placed before'} {where}"
        if kind == "payload":
            return f"are too heavy for the arm: {where}"
        if kind == "cup":
            return (
                f"need more than {where} to hold it at its final pose, coming home and "
                f"pushed home (the least needs {min(self.cup_need_n):.0f} N, with the "
                "safety factor)"
            )
        return f"leave the part nowhere to wait: {self.staging[0]}"


def drop_cause(check: ArmAtPart, grasp: Grasp, drops: Drops) -> str | None:
    """Why ``check``'s arm cannot use ``grasp`` (recorded in ``drops``), or None."""
    poses = check.poses
    for k, T in enumerate(poses):
        T_tcp = T @ grasp.T_part_tcp
        if not check.kin.ik(T_tcp):
            flange = T_tcp[:3, 3] - check.tool_length_m * T_tcp[:3, 2]
            drops.flange_m.append(float(np.linalg.norm(flange - check.shoulder)))
            drops.axis_m.append(float(np.linalg.norm(flange[:2] - check.shoulder[:2])))
            # The final pose first: a single pose given is the final one.
            if k == len(poses) - 1:
                where = _WHERE[0]
            else:
                where = _WHERE[1] if k == 0 else "along its finishing path"
            return _count(drops, "reach", where)
    meshes = [(geom, T) for _, geom, T in check.placed]
    names = [n for n, _, _ in check.placed]
    ends = [(poses[-1], _WHERE[0])] + ([(poses[0], _WHERE[1])] if len(poses) > 1 else [])
    for T, where in ends:
        if check.free_at(T, grasp, meshes, names):
            continue
        return _count(drops, _collision_cause(check, grasp, T, drops), where)
    problem = check.staging_problem(grasp)
    if problem is not None:
        drops.staging.append(problem)
        return _count(drops, "staging", "")
    return None


def _span(values: list[float]) -> str:
    lo, hi = f"{min(values):.2f}", f"{max(values):.2f}"
    return lo if lo == hi else f"{lo}–{hi}"


def _count(drops: Drops, kind: str, where: str) -> str:
    drops.causes[(kind, where)] += 1
    return kind


def _collision_cause(
    check: ArmAtPart, grasp: Grasp, T_part: NDArray[np.float64], drops: Drops
) -> str:
    """What the IK branches at ``T_part`` hit: "floor" if any branch meets the floor,
    else "self" if any folds into itself, else "parts" (those hit are counted)."""
    coll = check.model(grasp)
    T_tcp = T_part @ grasp.T_part_tcp
    causes = set()
    for sol in check.kin.ik(T_tcp):
        if coll.hits_floor(sol.q):
            causes.add("floor")
        elif coll.self_collides(sol.q):
            causes.add("self")
        else:
            causes.add("parts")
            if coll.hits_meshes(sol.q, [(check.carried, T_part)], exclude_tool_contact=True):
                drops.parts_hit["the part it holds"] += 1
            for name, geom, T in check.placed:
                if coll.hits_meshes(sol.q, [(geom, T)]):
                    drops.parts_hit[repr(name)] += 1
    if "floor" in causes:
        drops.floor_heights_m.append(float(T_tcp[2, 3] - check.floor_z))
        return "floor"
    return "self" if "self" in causes else "parts"
