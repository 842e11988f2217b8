"""Antipodal pairs on a part's surface and the grasp frames made from them.

Points sampled on the surface cast a ray inwards along their normal; where it
leaves the part, a second point is found. The pair is antipodal when the two
outward normals are opposite within ``normal_cos`` (ASAP and Fabrica keep
pairs whose normals agree to 0.95). Pairs are picked spread over the part and
over their families (``spread``); the TCP of a frame sits midway between a
pair's points with its x axis along the pair, approach directions (TCP z)
turned about that axis (``frames``).
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from furniplan.geometry.id_memo import IdMemo
from furniplan.grasps.jaws.rays import first_and_last_hits
from furniplan.grasps.jaws.vec3 import cross3


def has_opposite_faces(mesh: trimesh.Trimesh, normal_cos: float) -> bool:
    """Whether any two of the mesh's faces have normals opposite within ``normal_cos``."""
    n = np.unique(np.round(mesh.face_normals, 4), axis=0)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    # |a + b|^2 = 2 + 2 a.b: a.b <= -cos  <=>  |a - (-b)| <= sqrt(2 - 2 cos).
    dist, _ = cKDTree(n).query(-n, distance_upper_bound=np.sqrt(2.0 - 2.0 * normal_cos) + 1e-3)
    return bool(np.isfinite(dist).any())


Pairs = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
# A mesh's pairs do not depend on the gripper: two jaws search the same ones.
_PAIRS: IdMemo[Pairs] = IdMemo(64)


def antipodal_pairs(mesh: trimesh.Trimesh, samples: int, seed: int, normal_cos: float) -> Pairs:
    """(p, q, width): surface points, where their inward rays leave the part, and the
    distance between, for the antipodal pairs among ``samples`` sampled points.

    A ray gives two pairs where it leaves the part more than once: where it first
    leaves (a wall, a panel's thickness) and where it last does (across a tube or
    a hollow profile, whose outer walls the pads close on). The arrays are shared:
    read them, never write."""
    key = (id(mesh), samples, seed, normal_cos)
    known = _PAIRS.get(key, (mesh,))
    if known is None:
        known = _pairs(mesh, samples, seed, normal_cos)
        for a in known:
            a.setflags(write=False)
        _PAIRS.put(key, (mesh,), known)
    return known


def _pairs(mesh: trimesh.Trimesh, samples: int, seed: int, normal_cos: float) -> Pairs:
    points, faces = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    normals = mesh.face_normals[faces]
    ps, qs = [], []
    for hit, ray, tri in first_and_last_hits(mesh, points, -normals):
        opposite = np.einsum("ij,ij->i", normals[ray], mesh.face_normals[tri]) <= -normal_cos
        ps.append(points[ray][opposite])
        qs.append(hit[opposite])
    p, q = np.vstack(ps), np.vstack(qs)
    width = np.linalg.norm(q - p, axis=1)
    # A ray leaving once gives the same pair twice: keep one.
    n_first = len(ps[0])
    dup = np.zeros(len(p), dtype=bool)
    if n_first and len(p) > n_first:
        first = {np.round(np.r_[a, b], 9).tobytes() for a, b in zip(ps[0], qs[0], strict=True)}
        dup[n_first:] = [np.round(np.r_[a, b], 9).tobytes() in first
                         for a, b in zip(ps[1], qs[1], strict=True)]  # fmt: skip
    return p[~dup], q[~dup], width[~dup]


# Pairs as the search ranks them: their centres, grasp axes and widths.
PairAxes = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def spread(
    pairs: PairAxes,
    order: list[int],
    gap: float,
    k: int,
    before: list[int] | None = None,
) -> list[int]:
    """Up to ``k`` of ``order`` (best first), indices into ``pairs`` (each pair's
    centre, grasp axis and width), each ``gap`` from those taken before,
    taken in turn from each family of pairs (the same axis up to sign and the same
    width to the millimetre, best family first): a groove through the centre
    must not use up every pick before the panel's own thickness is tried.

    before: pairs tried in earlier rounds; when given, each family's pick is instead
    the one farthest from its family's pairs tried so far (a plate's rim, after
    the pairs nearest the centre of mass failed), down to ``gap``."""
    centre, axis, width = pairs
    lead = np.argmax(np.abs(axis) > 1e-6, axis=1)  # each axis's first non-zero component
    sign = np.sign(axis[np.arange(len(axis)), lead])
    key = np.column_stack([np.round(axis * sign[:, None], 1), np.round(width * 1e3)])
    families: dict[tuple[float, ...], list[int]] = {}
    for i in order:
        families.setdefault(tuple(key[i].tolist()), []).append(int(i))
    queues = list(families.values())  # in order of each family's best pair
    taken: list[int] = []
    mine: dict[int, list[int]] = {id(q): [] for q in queues}  # each family's pairs tried
    if before is not None:
        for i in before:
            fam = families.get(tuple(key[i].tolist()))
            if fam is not None:
                mine[id(fam)].append(int(i))
    while queues and len(taken) < k:
        left = []
        for queue in queues:
            near = mine[id(queue)]
            if before is not None and near:
                d = np.linalg.norm(centre[queue][:, None] - centre[near][None], axis=2).min(axis=1)
                best = int(np.argmax(d))
                i = queue.pop(best)
                if d[best] >= gap:
                    taken.append(i)
                    near.append(i)
                else:
                    queue.clear()  # the family is covered
            else:
                while queue:
                    i = queue.pop(0)
                    if all(np.linalg.norm(centre[i] - centre[j]) >= gap for j in taken):
                        taken.append(i)
                        near.append(i)
                        break
            if queue:
                left.append(queue)
            if len(taken) == k:
                break
        queues = left
    return taken


def frames_about(
    centre: NDArray[np.float64], axis: NDArray[np.float64], angles: int
) -> list[NDArray[np.float64]]:
    """T_part_tcp at ``centre``: x along the grasp axis, z turned about it in ``angles`` steps."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = cross3(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = cross3(axis, e1)
    out = []
    for k in range(angles):
        a = 2.0 * np.pi * k / angles
        z = np.cos(a) * e1 + np.sin(a) * e2
        T = np.eye(4)
        T[:3, :3] = np.column_stack([axis, cross3(z, axis), z])
        T[:3, 3] = centre
        out.append(T)
    return out
