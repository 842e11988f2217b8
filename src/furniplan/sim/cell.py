"""The kinematic scene of a plan, posed at any instant: arms on their trajectories,
held parts on their tools, released parts where they were let go, the rest staged."""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.part import Part
from furniplan.geometry.poses import invert
from furniplan.plan import Plan
from furniplan.plan_timeline import PlanTimeline
from furniplan.sim.arms import URGeometry
from furniplan.sim.grip_checks import cup_on_surface, jaws_on_surface, pose_error
from furniplan.sim.mjcf import PartBody, SceneOptions, build_scene

if TYPE_CHECKING:
    import trimesh


class Cell:
    """The kinematic scene of a plan, posed at any instant with ``set_time``.

    parts: the parts the plan places; they start at their staging poses.
    pick_errors: per hold of ``timeline.holds``, (mm, deg) between where the
        grasp puts the part when suction starts and where the part is.
    margin_m: contacts are reported from this distance apart (0: only overlaps).
    """

    def __init__(
        self,
        plan: Plan,
        parts: list[Part],
        geometry: URGeometry,
        pieces: dict[str, tuple[trimesh.Trimesh, ...]],
        timeline: PlanTimeline | None = None,
        margin_m: float = 0.0,
    ) -> None:
        self.timeline = timeline or PlanTimeline(plan)
        self.plan = plan
        self.parts = parts
        steps_by_part = {s.part: s for s in plan.steps}
        self.tools = plan.tools
        # Every tool each arm carries, spec → record (one, under "", without changes).
        self.tool_sets = {a: plan.tool_records(a) for a in plan.T_world_base}
        self.initial = {
            p.name: np.asarray(steps_by_part[p.name].T_world_staged, float) for p in parts
        }
        self.scene = build_scene(
            plan.T_world_base,
            geometry,
            [PartBody(p.name, pieces[p.name], self.initial[p.name]) for p in parts],
            options=SceneOptions(margin_m=margin_m, density_kg_m3=plan.density_kg_m3),
        )
        # Per hold: its grasp, where it lets go of its part, and whether the pick finds
        # the part there. The first hold of a part uses its step's grasp; a later one (a
        # holding arm regrasping a placed part) grips the part where the cup meets it.
        meshes = {p.name: p.mesh for p in parts}
        self.grasps: list[NDArray[np.float64]] = []
        self.released: list[NDArray[np.float64]] = []
        self.pick_errors: list[tuple[float, float]] = []
        holds = self.timeline.holds
        for k, h in enumerate(holds):
            prev = [i for i, g in enumerate(holds[:k]) if g.part == h.part]
            T_tcp = self._tcp_at(h.arm, h.start_s)
            if prev:
                T_part = self._part_at(prev[-1], holds, h.start_s)
                grasp = invert(T_part) @ T_tcp
                rec = plan.tool_at(h.arm, h.start_s)
                if rec.get("kind") == "parallel":
                    self.pick_errors.append(self._jaws_error(h, meshes[h.part], grasp))
                else:
                    self.pick_errors.append(cup_on_surface(meshes[h.part], grasp))
            else:
                grasp = h.T_part_tcp
                err = pose_error(T_tcp @ invert(grasp), self.initial[h.part])
                if plan.tool_at(h.arm, h.start_s).get("kind") == "parallel":
                    # The pads close on the part where it lies: faces they bear on under them.
                    miss, deg = self._jaws_error(h, meshes[h.part], grasp)
                    err = (max(err[0], miss), max(err[1], deg))
                self.pick_errors.append(err)
            self.grasps.append(grasp)
            self.released.append(self._tcp_at(h.arm, h.end_s) @ invert(grasp))
        # Per part, its holds in order as (start, end, arm, hold index): read at every sample.
        self._part_holds = [
            (
                p.name,
                [(h.start_s, h.end_s, h.arm, k) for k, h in enumerate(holds) if h.part == p.name],
            )
            for p in parts
        ]
        self._posed: dict[str, NDArray[np.float64]] = {}  # the pose each part was set to
        self._grasp_part = [invert(g) for g in self.grasps]  # T_tcp_part per hold
        self._jawed = [a for a in self.timeline.arms if a in self.scene.jaw_qadr]

    def _part_at(self, k: int, holds: tuple, t: float) -> NDArray[np.float64]:
        """Where hold ``k`` (made before) leaves its part at time ``t``: in its grip while
        it lasts (a hold handed over at the part's final pose), else where it let go."""
        h = holds[k]
        if t < h.end_s:
            return self._tcp_at(h.arm, t) @ invert(self.grasps[k])
        return self.released[k]

    def _jaws_error(
        self, h, mesh: trimesh.Trimesh, grasp: NDArray[np.float64]
    ) -> tuple[float, float]:  # noqa: ANN001
        """``jaws_on_surface`` for hold ``h``: the jaws as they open round the part just
        before they close on it, over the pads of the arm's tool."""
        rec = self.plan.tool_at(h.arm, h.start_s)
        opening = self.timeline.jaw_width(h.arm, h.start_s - 1e-6)
        pad = None
        if "pad_width_m" in rec and "pad_length_m" in rec:
            pad = (float(rec["pad_width_m"]), float(rec["pad_length_m"]))  # type: ignore[arg-type]
        return jaws_on_surface(mesh, grasp, opening, pad)

    def jaw_width(self, arm: str, t: float) -> float:
        """Pads apart at time t (``PlanTimeline.jaw_width``)."""
        return self.timeline.jaw_width(arm, t)

    def mount_tools(self, t: float) -> None:
        """Switch on each arm's tool at time t (arms that change tools)."""
        for a in self.scene.tool_geoms:
            spec = self.plan.tool_spec_at(a, t)
            if spec is not None:
                self.scene.set_tool(a, spec)

    def _tcp_at(self, arm: str, t: float) -> NDArray[np.float64]:
        self.mount_tools(t)
        for a in self.timeline.arms:
            self.scene.set_arm(a, self.timeline.q(a, t))
        self.scene.kinematics()
        return self.scene.tcp_pose(arm)

    def set_time(self, t: float) -> dict[str, str]:
        """Pose arms and parts at time ``t`` and find contacts; returns part → holding arm."""
        tl, scene = self.timeline, self.scene
        self.mount_tools(t)
        for a in tl.arms:
            scene.set_arm(a, tl.q(a, t))
        for a in self._jawed:  # a cup's arm has no jaws to open
            scene.set_jaws(a, self.jaw_width(a, t))
        holders: dict[str, str] = {}
        tcp: dict[str, NDArray[np.float64]] = {}
        posed = self._posed
        for name, holds in self._part_holds:
            # Held by the first hold spanning t; else where the last hold ended before t
            # let go of it; else staged.
            T = self.initial[name]
            for start, end, arm, k in holds:
                if start <= t <= end:
                    if arm not in tcp:
                        if not tcp:  # the tools' poses, for the first part held; contacts below
                            mujoco.mj_kinematics(scene.model, scene.data)
                        tcp[arm] = scene.tcp_pose(arm)
                    T = tcp[arm] @ self._grasp_part[k]
                    holders[name] = arm
                    break
                if end < t:
                    T = self.released[k]
            if posed.get(name) is not T:  # a part at rest keeps its pose's array
                scene.set_part(name, T)
                posed[name] = T
        scene.kinematics()
        return holders
