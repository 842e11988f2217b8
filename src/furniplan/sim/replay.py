"""Kinematic replay of a plan in MuJoCo: contacts, joint limits, poses.

Both arms are driven through their trajectories at fine steps; parts held by
suction follow the tool rigidly (T_world_part = T_world_tcp · inv(T_part_tcp)),
parts released stay where they were let go, parts not yet picked wait at their
staging poses. Every contact deeper than the tolerance is reported, except the
cup against the part it holds and what the finished assembly itself contains
(parts touching or overlapping each other or the floor at their final poses
may do so by as much as they do there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.plan import Plan
from furniplan.sim.arms import JOINT_LIMIT_RAD, JOINT_SPEED_RAD_S, URGeometry
from furniplan.sim.mjcf import TOOL_LINK, Entity, PartBody, build_scene
from furniplan.sim.report import Collision, LimitViolation, PoseError
from furniplan.sim.timeline import REST_Q, Timeline

JUMP_RAD = 1e-4  # a segment starting this far from where the arm is jumps


@dataclass(frozen=True, eq=False)
class StepState:
    """The cell at the end of one step, for the gravity check.

    q: arm → (6,) joints; part_poses: part → (4, 4) for the parts picked so far;
    held: part → the arm holding it at that instant.
    """

    step: int
    time_s: float
    q: dict[str, NDArray[np.float64]]
    part_poses: dict[str, NDArray[np.float64]]
    held: dict[str, str]


@dataclass(frozen=True, eq=False)
class ReplayResult:
    collisions: tuple[Collision, ...]
    pose_errors: tuple[PoseError, ...]
    limit_violations: tuple[LimitViolation, ...]
    problems: tuple[str, ...]
    step_states: tuple[StepState, ...]
    samples: int


def pose_error(T_a: NDArray[np.float64], T_b: NDArray[np.float64]) -> tuple[float, float]:
    """(position mm, rotation deg) between two poses."""
    dp = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])) * 1e3
    R = T_a[:3, :3].T @ T_b[:3, :3]
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    return dp, float(np.degrees(np.arccos(c)))


def _cup_on_surface(mesh: trimesh.Trimesh, T_part_tcp: NDArray[np.float64]) -> tuple[float, float]:
    """(mm, deg) by which a cup at ``T_part_tcp`` misses the part's surface: the cup
    centre's distance from the mesh, and the tool axis's angle from the inward normal
    of the face nearest it."""
    point = T_part_tcp[None, :3, 3]
    _, distance, face = trimesh.proximity.closest_point(mesh, point)
    inward = -mesh.face_normals[int(face[0])]
    c = float(np.clip(inward @ T_part_tcp[:3, 2], -1.0, 1.0))
    return float(distance[0]) * 1e3, float(np.degrees(np.arccos(c)))


PAD_GRID = (5, 12)  # points across and along each pad where the pick check closes it
PAD_TOL_M = 5e-5  # pad points this near a pad's first contact touch the part


def _jaws_on_surface(
    mesh: trimesh.Trimesh,
    T_part_tcp: NDArray[np.float64],
    opening_m: float,
    pad_m: tuple[float, float] | None = None,
) -> tuple[float, float]:
    """(mm, deg) by which jaws open ``opening_m`` and closing at ``T_part_tcp`` miss the
    part. Each pad closes from half the opening towards the TCP along the grasp axis
    and stops at the first surface it meets from outside (a bore or pocket between
    the pads is never touched): the miss is how far beyond the open pad the part
    goes where the pad starts inside it (inf where a pad meets nothing), the angle
    the largest between the axis and the faces the pads touch.

    pad_m: (width, length) of the pads (across the grasp axis in TCP y, along the
    fingers in TCP z); each pad then closes at a grid of ``PAD_GRID`` points over
    its face, not only on the axis through the TCP, and touches the part at the
    points within ``PAD_TOL_M`` of its first contact: a pad may hold the part with
    part of its face (its tips on a part thinner than the pads)."""
    x, y, z, c = T_part_tcp[:3, 0], T_part_tcp[:3, 1], T_part_tcp[:3, 2], T_part_tcp[:3, 3]
    half = 0.5 * opening_m
    if pad_m is None:
        offsets = [(0.0, 0.0)]
    else:
        ny, nz = PAD_GRID
        offsets = [
            (((i + 0.5) / ny - 0.5) * pad_m[0], ((j + 0.5) / nz - 0.5) * pad_m[1])
            for i in range(ny)
            for j in range(nz)
        ]
    miss, angle = 0.0, 0.0
    for d in (x, -x):
        touches: list[tuple[float, float]] = []  # (distance from the TCP plane, cos)
        points = np.array([c + dy * y + dz * z for dy, dz in offsets])
        rays = np.broadcast_to(d, points.shape)
        hit, ray, tri = mesh.ray.intersects_location(points, rays, multiple_hits=True)
        ray = np.asarray(ray, dtype=np.int64)
        t_all = np.einsum("ij,j->i", np.asarray(hit, dtype=float).reshape(-1, 3) - points[ray], d)
        for k in range(len(points)):
            mine = (ray == k) & (t_all > 1e-9)
            t, tri_k = t_all[mine], np.asarray(tri)[mine]
            order = np.argsort(t)
            t, tri_k = t[order], tri_k[order]
            facing = mesh.face_normals[tri_k] @ d  # > 0: the surface faces the closing pad
            inside = np.flatnonzero(t <= half)
            if len(inside) and facing[inside[-1]] > 0.0:
                j = int(inside[-1])
                touches.append((float(t[j]), float(min(abs(facing[j]), 1.0))))
                continue
            beyond = np.flatnonzero(t > half)
            if len(inside) or (len(beyond) and facing[beyond[0]] > 0.0):
                # The pad starts inside the part: by how far it goes on beyond the pad.
                if not len(beyond):
                    return math.inf, 90.0
                miss = max(miss, float(t[beyond[0]] - half) * 1e3)
        if not touches:
            if pad_m is None and miss > 0.0:
                continue
            return math.inf, 90.0
        first = max(t for t, _ in touches)
        for t, cos in touches:
            if t >= first - PAD_TOL_M:
                angle = max(angle, float(np.degrees(np.arccos(cos))))
    return miss, angle


def _inv(T: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def _pair_key(a: Entity, b: Entity) -> tuple[str, str]:
    la, lb = a.label, b.label
    return (la, lb) if la <= lb else (lb, la)


def final_contacts(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    margin_m: float = 0.0,
) -> list[tuple[Entity, Entity, float]]:
    """Part-part and part-floor pairs closer than ``margin_m`` at the final poses,
    each with its signed distance (m, negative when they overlap)."""
    scene = build_scene(
        T_world_base,
        geometry,
        [PartBody(p.name, pieces[p.name], p.T_world_part) for p in assembly.parts],
        margin_m=margin_m,
    )
    for arm in scene.arm_qadr:
        scene.set_arm(arm, REST_Q)
    scene.kinematics()
    d = scene.data
    out = []
    for k in range(d.ncon):
        g1, g2 = d.contact.geom[k]
        e1, e2 = scene.geom_entity[g1], scene.geom_entity[g2]
        if e1.kind != "arm" and e2.kind != "arm":
            out.append((e1, e2, float(d.contact.dist[k])))
    return out


def baseline_depths(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
) -> dict[tuple[str, str], float]:
    """Penetration depth (m) of each part-part and part-floor pair at the final poses."""
    depths: dict[tuple[str, str], float] = {}
    for e1, e2, dist in final_contacts(T_world_base, geometry, assembly, pieces):
        key = _pair_key(e1, e2)
        depths[key] = max(depths.get(key, 0.0), -dist)
    return depths


def touching_parts(
    T_world_base: dict[str, NDArray[np.float64]],
    geometry: URGeometry,
    assembly: Assembly,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    contact_m: float,
) -> set[tuple[str, str]]:
    """Pairs of part names within ``contact_m`` of each other at the final poses."""
    pairs = set()
    for e1, e2, _ in final_contacts(T_world_base, geometry, assembly, pieces, contact_m):
        if e1.kind == "part" and e2.kind == "part" and e1.part and e2.part:
            pairs.add((min(e1.part, e2.part), max(e1.part, e2.part)))
    return pairs


class _ContactLog:
    """Merges a pair's contact over consecutive samples into one ``Collision``."""

    def __init__(self) -> None:
        self.open: dict[tuple[str, str], dict] = {}
        self.done: list[Collision] = []

    def add(self, key, sample: int, t: float, step, depth: float, pos) -> None:
        rec = self.open.get(key)
        if rec is not None and rec["last"] >= sample - 1:
            rec["last"], rec["end"] = sample, t
            if depth > rec["depth"]:
                rec.update(depth=depth, time=t, pos=pos)
            return
        if rec is not None:
            self._close(key)
        self.open[key] = dict(
            first=sample, last=sample, start=t, end=t, step=step, depth=depth, time=t, pos=pos
        )

    def _close(self, key) -> None:
        r = self.open.pop(key)
        self.done.append(
            Collision(
                key[0],
                key[1],
                r["step"],
                r["start"],
                r["end"],
                r["depth"],
                r["time"],
                (float(r["pos"][0]), float(r["pos"][1]), float(r["pos"][2])),
            )
        )

    def finish(self) -> tuple[Collision, ...]:
        for key in list(self.open):
            self._close(key)
        return tuple(sorted(self.done, key=lambda c: (c.start_s, c.body_a, c.body_b)))


def _sample_times(
    timeline: Timeline, joint_step_rad: float, motion_step_m: float, reach_m: float
) -> NDArray[np.float64]:
    """Sample instants: every breakpoint, and between two so that no joint turns more
    than ``joint_step_rad`` and no point within ``reach_m`` of a joint moves more than
    ``motion_step_m``."""
    bps = timeline.breakpoints()
    out = [bps[:1]]
    for t0, t1 in zip(bps[:-1], bps[1:], strict=False):
        n = 1
        for arm in timeline.arms:
            dq = np.abs(timeline.q(arm, t1) - timeline.q(arm, t0))
            n = max(
                n,
                math.ceil(dq.max() / joint_step_rad),
                math.ceil(dq.sum() * reach_m / motion_step_m),
            )
        out.append(np.linspace(t0, t1, n + 1)[1:])
    return np.concatenate(out)


def _limit_checks(timeline: Timeline) -> list[LimitViolation]:
    found: list[LimitViolation] = []
    limits = np.array(JOINT_LIMIT_RAD)
    for arm, segs in timeline.segments.items():
        prev_q = None
        for seg in segs:
            q = np.asarray(seg.q, dtype=float)
            times = np.asarray(seg.times, dtype=float)
            over = np.abs(q) > limits + 1e-9
            for i, j in zip(*np.nonzero(over), strict=False):
                found.append(
                    LimitViolation(
                        arm,
                        int(j) + 1,
                        "position",
                        float(times[i]),
                        timeline.step_at(float(times[i])),
                        float(q[i, j]),
                        float(limits[j]),
                    )
                )
            if len(times) > 1:
                speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
                i_max, j_max = np.unravel_index(np.argmax(speed), speed.shape)
                if speed[i_max, j_max] > JOINT_SPEED_RAD_S + 1e-9:
                    t = float(times[i_max])
                    found.append(
                        LimitViolation(
                            arm,
                            int(j_max) + 1,
                            "speed",
                            t,
                            timeline.step_at(t),
                            float(speed[i_max, j_max]),
                            JOINT_SPEED_RAD_S,
                        )
                    )
            if prev_q is not None:
                jump = np.abs(q[0] - prev_q)
                if jump.max() > JUMP_RAD:
                    j = int(np.argmax(jump))
                    found.append(
                        LimitViolation(
                            arm,
                            j + 1,
                            "jump",
                            seg.start_s,
                            timeline.step_at(seg.start_s),
                            float(jump[j]),
                            JUMP_RAD,
                        )
                    )
            prev_q = q[-1]
    return found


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
        timeline: Timeline | None = None,
        margin_m: float = 0.0,
    ) -> None:
        self.timeline = timeline or Timeline(plan)
        self.parts = parts
        steps_by_part = {s.part: s for s in plan.steps}
        self.tools = plan.tools
        self.initial = {
            p.name: np.asarray(steps_by_part[p.name].T_world_staged, float) for p in parts
        }
        self.scene = build_scene(
            plan.T_world_base,
            geometry,
            [PartBody(p.name, pieces[p.name], self.initial[p.name]) for p in parts],
            margin_m=margin_m,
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
                T_part = self.released[prev[-1]]
                grasp = _inv(T_part) @ T_tcp
                rec = self.tools.get(h.arm, {})
                if rec.get("kind") == "parallel":
                    self.pick_errors.append(self._jaws_error(h, meshes[h.part], grasp))
                else:
                    self.pick_errors.append(_cup_on_surface(meshes[h.part], grasp))
            else:
                grasp = h.T_part_tcp
                err = pose_error(T_tcp @ _inv(grasp), self.initial[h.part])
                if self.tools.get(h.arm, {}).get("kind") == "parallel":
                    # The pads close on the part where it lies: square faces under them.
                    miss, deg = self._jaws_error(h, meshes[h.part], grasp)
                    err = (max(err[0], miss), max(err[1], deg))
                self.pick_errors.append(err)
            self.grasps.append(grasp)
            self.released.append(self._tcp_at(h.arm, h.end_s) @ _inv(grasp))
        self._hold_index = {id(h): k for k, h in enumerate(holds)}

    def _jaws_error(
        self, h, mesh: trimesh.Trimesh, grasp: NDArray[np.float64]
    ) -> tuple[float, float]:  # noqa: ANN001
        """``_jaws_on_surface`` for hold ``h``: the jaws as they open round the part just
        before they close on it, over the pads of the arm's tool."""
        rec = self.tools.get(h.arm, {})
        opening = self.timeline.jaw_width(h.arm, h.start_s - 1e-6)
        pad = None
        if "pad_width_m" in rec and "pad_length_m" in rec:
            pad = (float(rec["pad_width_m"]), float(rec["pad_length_m"]))  # type: ignore[arg-type]
        return _jaws_on_surface(mesh, grasp, opening, pad)

    def jaw_width(self, arm: str, t: float) -> float:
        """Pads apart at time t (``Timeline.jaw_width``)."""
        return self.timeline.jaw_width(arm, t)

    def _tcp_at(self, arm: str, t: float) -> NDArray[np.float64]:
        for a in self.timeline.arms:
            self.scene.set_arm(a, self.timeline.q(a, t))
        self.scene.kinematics()
        return self.scene.tcp_pose(arm)

    def set_time(self, t: float) -> dict[str, str]:
        """Pose arms and parts at time ``t`` and find contacts; returns part → holding arm."""
        tl, scene = self.timeline, self.scene
        for a in tl.arms:
            scene.set_arm(a, tl.q(a, t))
            scene.set_jaws(a, self.jaw_width(a, t))
        scene.kinematics()
        holders: dict[str, str] = {}
        for p in self.parts:
            h = tl.held_by(p.name, t)
            if h is not None:
                T = scene.tcp_pose(h.arm) @ _inv(self.grasps[self._hold_index[id(h)]])
                holders[p.name] = h.arm
            else:
                last = tl.last_hold_before(p.name, t)
                T = (
                    self.initial[p.name]
                    if last is None
                    else self.released[self._hold_index[id(last)]]
                )
            scene.set_part(p.name, T)
        scene.kinematics()
        return holders


def replay(
    plan: Plan,
    assembly: Assembly,
    geometry: URGeometry,
    pieces: dict[str, tuple[trimesh.Trimesh, ...]],
    *,
    tolerance_m: float = 1e-3,
    rotation_tolerance_deg: float = 0.25,
    joint_step_rad: float = 0.01,
    motion_step_m: float | None = None,
) -> ReplayResult:
    """Drive the plan through MuJoCo kinematically and collect what goes wrong.

    pieces: part name → convex meshes (part frame) standing in for it.
    motion_step_m: largest motion of any arm or part point between samples;
        default: 5 mm, or half the thinnest part if thinner.
    """
    timeline = Timeline(plan)
    problems = list(timeline.problems)
    names = set(assembly.names)
    steps_by_part = {s.part: s for s in plan.steps}
    for s in plan.steps:
        if s.part not in names:
            problems.append(f"step {s.index} places {s.part!r}, which is not in the assembly")
    for name in assembly.names:
        if name not in steps_by_part:
            problems.append(f"part {name!r} is never placed by the plan")
    parts = [p for p in assembly.parts if p.name in steps_by_part]
    if motion_step_m is None:
        motion_step_m = min([5e-3] + [0.5 * p.thickness_m for p in assembly.parts])

    cell = Cell(plan, [p for p in parts], geometry, pieces, timeline)
    scene = cell.scene
    allowed = baseline_depths(plan.T_world_base, geometry, assembly, pieces)
    pose_errors = [
        PoseError(
            h.part,
            "pick",
            dp,
            dr,
            dp <= tolerance_m * 1e3 and dr <= rotation_tolerance_deg,
            h.start_s,
        )
        for h, (dp, dr) in zip(timeline.holds, cell.pick_errors, strict=True)
    ]

    part_radius = max(
        [
            float(np.linalg.norm(p.mesh.vertices, axis=1).max()) + geometry.tool_length_m
            for p in parts
        ]
        + [0.0]
    )
    reach = (
        float(np.sum(np.abs(geometry.a)) + np.sum(geometry.d))
        + geometry.tool_length_m
        + part_radius
    )
    times = _sample_times(timeline, joint_step_rad, motion_step_m, reach)
    step_ends = {s.end_s: s.index for s in plan.steps}
    log = _ContactLog()
    d = scene.data
    step_states: list[StepState] = []
    for n, t_sample in enumerate(times):
        if n % 64 == 0:
            deadline.check(f"{n} of {len(times)} samples replayed")
        t = float(t_sample)
        holders = cell.set_time(t)
        if d.ncon:
            dist = d.contact.dist[: d.ncon]
            for k in map(int, np.nonzero(dist < -tolerance_m)[0]):
                g1, g2 = d.contact.geom[k]
                e1, e2 = scene.geom_entity[g1], scene.geom_entity[g2]
                depth = -float(dist[k])
                if _cup_on_its_part(e1, e2, holders):
                    continue
                key = _pair_key(e1, e2)
                if depth <= allowed.get(key, 0.0) + tolerance_m:
                    continue
                log.add(key, n, t, timeline.step_at(t), depth, d.contact.pos[k].copy())
        if t in step_ends:
            step_states.append(
                StepState(
                    step_ends[t],
                    t,
                    {a: timeline.q(a, t) for a in timeline.arms},
                    {
                        p.name: scene.part_pose(p.name)
                        for p in parts
                        if steps_by_part[p.name].index <= step_ends[t]
                    },
                    holders,
                )
            )
    for p in assembly.parts:
        if p.name not in steps_by_part:
            continue
        final = scene.part_pose(p.name)
        dp, dr = pose_error(final, p.T_world_part)
        ok = dp <= tolerance_m * 1e3 and dr <= rotation_tolerance_deg
        pose_errors.append(PoseError(p.name, "final", dp, dr, ok, float(times[-1])))
    return ReplayResult(
        log.finish(),
        tuple(pose_errors),
        tuple(_limit_checks(timeline)),
        tuple(problems),
        tuple(sorted(step_states, key=lambda s: s.step)),
        len(times),
    )


def _cup_on_its_part(e1: Entity, e2: Entity, holders: dict[str, str]) -> bool:
    for tool, part in ((e1, e2), (e2, e1)):
        if tool.kind == "arm" and tool.link == TOOL_LINK and part.kind == "part":
            return holders.get(part.part or "") == tool.arm
    return False
