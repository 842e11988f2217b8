"""Convex pieces of a part mesh, for MuJoCo, which collides a mesh by its convex hull.

Polygonal furniture is bounded by planes, so a non-convex part (an L, a notched
panel) is cut exactly into convex pieces along the planes of the faces that
meet at its concave edges. Cuts are made with manifold3d; a part that is not a
closed manifold, or that needs too many pieces, falls back to its hull and
says so. A hull contains what it stands for, so it never hides a collision but
may report one that is not there (the middle of a ring); ``approximate_pieces``
decomposes such a part closely with CoACD (a bent rod or tube, whose
tessellation no face planes cut cleanly), for the validation to replay it again.
CoACD takes seconds to a minute a part, so its pieces are kept on disk, named
by the mesh's content and CoACD's settings (``cache_dir``): the same part
validated again, in this plan or another, reads them back. The cut pieces are
kept so too, named by the mesh, the settings and this module's code (cutting
needs trimesh, which a replay otherwise does without).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import manifold3d
import numpy as np

from furniplan.disk_cache import cache_dir, open_arrays, save_arrays
from furniplan.geometry.stored_mesh import StoredMesh

if TYPE_CHECKING:
    import trimesh

CONVEX_VOLUME_RATIO = 0.995  # a piece filling this share of its hull counts as convex
# Above this a part is used as its hull: small grooves and holes are not worth
# dozens of pieces, and what the hull overlaps at the final pose is allowed anyway.
NEARLY_CONVEX_RATIO = 0.97
MAX_PIECES = 24
MAX_CUT_PLANES = 8
# Cutting exactly in the plane of a face leaves zero-thickness fins; a cut just
# beside it (either way, the better kept) leaves only a negligible sliver.
CUT_SHIFT_M = 1e-6
# CoACD's concavity bound, a share of the part's size: a 440 mm bent-rod frame's
# pieces stand at most about 1.6 mm off its surface, within a gripper's clearance.
APPROX_CONCAVITY = 0.005
APPROX_MAX_PIECES = 64  # a ring's round needs about 50
APPROX_SEED = 0  # CoACD is randomised: the same pieces on every run


@dataclass(frozen=True, eq=False)
class ConvexPieces:
    """A part's collision geometry.

    pieces: convex meshes in the part frame, metres, together covering the part.
    exact: True when the pieces are the part itself (convex, or cut exactly);
        False when some piece is only a hull of a non-convex region.
    note: why the pieces are not exact, or "" when they are.
    """

    pieces: tuple[trimesh.Trimesh, ...]
    exact: bool
    note: str = ""


def _fill_ratio(mesh: trimesh.Trimesh) -> float:
    if len(mesh.faces) < 4:
        return 1.0
    hull = mesh.convex_hull.volume
    return float(mesh.volume / hull) if hull > 0 else 1.0


def _to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    m = manifold3d.Mesh(
        vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
        tri_verts=np.asarray(mesh.faces, dtype=np.uint32),
    )
    return manifold3d.Manifold(m)


def _to_trimesh(man: manifold3d.Manifold) -> trimesh.Trimesh:
    import trimesh

    out = man.to_mesh()
    mesh = trimesh.Trimesh(
        vertices=np.asarray(out.vert_properties, dtype=float)[:, :3],
        faces=np.asarray(out.tri_verts),
    )
    # cuts leave slivers and unused vertices on the plane that would swell hulls
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-9))
    mesh.remove_unreferenced_vertices()
    return mesh


def _cut_planes(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, float]]:
    """Planes (normal, offset) of the faces at concave edges, largest faces first,
    deduplicated, at most MAX_CUT_PLANES."""
    concave = ~mesh.face_adjacency_convex
    faces = np.unique(mesh.face_adjacency[concave].ravel())
    faces = faces[np.argsort(-mesh.area_faces[faces])]
    planes: list[tuple[np.ndarray, float]] = []
    for f in faces:
        n = mesh.face_normals[f]
        off = float(n @ mesh.triangles[f, 0])
        if not any(abs(n @ m - 1) < 1e-6 and abs(off - o) < 1e-7 for m, o in planes):
            planes.append((n, off))
            if len(planes) == MAX_CUT_PLANES:
                break
    return planes


def _waste(man: manifold3d.Manifold) -> float:
    """Hull volume not filled by the piece: 0 for a convex piece."""
    return max(0.0, man.hull().volume() - man.volume())


def _split(man: manifold3d.Manifold, budget: int, min_volume: float) -> list[manifold3d.Manifold]:
    """Cut ``man`` into at most ``budget`` pieces, each as convex as the cuts allow."""
    convex_waste = (1 - CONVEX_VOLUME_RATIO) * man.volume()
    if budget < 2 or _waste(man) <= convex_waste:
        return [man]
    best: tuple[float, manifold3d.Manifold, manifold3d.Manifold] | None = None
    for n, off in _cut_planes(_to_trimesh(man)):
        for shift in (-CUT_SHIFT_M, CUT_SHIFT_M):
            pos, neg = man.split_by_plane(tuple(float(x) for x in n), off + shift)
            if pos.volume() < min_volume or neg.volume() < min_volume:
                continue  # the plane only grazes the piece
            # the cut that wastes least hull volume leaves the most convex halves
            waste = _waste(pos) + _waste(neg)
            if best is None or waste < best[0]:
                best = (waste, pos, neg)
        if best is not None and best[0] <= convex_waste:
            break  # both halves convex: no better cut to look for
    if best is None:
        return [man]
    _, pos, neg = best
    first = _split(pos, budget - 1, min_volume)
    return first + _split(neg, budget - len(first), min_volume)


def convex_pieces(
    mesh: trimesh.Trimesh, nearly_convex_ratio: float = NEARLY_CONVEX_RATIO
) -> ConvexPieces:
    """Split ``mesh`` into convex pieces (see module docstring); a body filling at least
    ``nearly_convex_ratio`` of its hull is used as its hull (1.0: every one is cut).
    Read from the cache when this mesh was cut so before (``StoredMesh`` pieces)."""
    path = cache_dir() / "convex" / f"{_cut_key(mesh, nearly_convex_ratio)}.npz"
    found = _read_cut(path)
    if found is None:
        found = _cut_pieces(mesh, nearly_convex_ratio)
        _write_cut(path, found)
    return found


def _cut_pieces(mesh: trimesh.Trimesh, nearly_convex_ratio: float) -> ConvexPieces:
    """``convex_pieces``, computed."""
    if not mesh.is_watertight:
        return ConvexPieces(
            (mesh.convex_hull,), False, "mesh is not closed: collides as its convex hull"
        )
    if _fill_ratio(mesh) >= CONVEX_VOLUME_RATIO:
        return ConvexPieces((mesh,), True)
    pieces: list[trimesh.Trimesh] = []
    exact = True
    components = mesh.split(only_watertight=False)
    if len(components) > MAX_PIECES:
        return ConvexPieces(
            (mesh.convex_hull,), False, f"{len(components)} separate bodies: uses its hull"
        )
    notes = []
    for i, component in enumerate(components):
        fill = _fill_ratio(component)
        if fill >= CONVEX_VOLUME_RATIO:
            pieces.append(component)
            continue
        if fill >= nearly_convex_ratio:
            pieces.append(component.convex_hull)
            exact = False
            notes.append(f"nearly convex (fill {fill:.3f}): collides as its hull")
            continue
        budget = MAX_PIECES - len(pieces) - (len(components) - i - 1)
        parts = _split(_to_manifold(component), budget, 1e-6 * component.volume)
        meshes = [_to_trimesh(p) for p in parts]
        if any(_fill_ratio(m) < CONVEX_VOLUME_RATIO for m in meshes):
            exact = False
            notes.append("some regions stay non-convex after cutting: their hulls collide")
        pieces.extend(meshes)
    return ConvexPieces(tuple(pieces), exact, "; ".join(dict.fromkeys(notes)))


def approximate_pieces(mesh: trimesh.Trimesh) -> ConvexPieces:
    """CoACD's convex pieces of the closed ``mesh`` (seconds to a minute, or read
    from the cache): a close cover of a part the cuts leave non-convex, though not
    the part exactly."""
    path = cache_dir() / "coacd" / f"{_coacd_key(mesh)}.npz"
    found = _read_pieces(path)
    if found is None:
        import coacd  # only here: most parts are cut exactly, or their pieces are cached

        coacd.set_log_level("error")
        found = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces),
                                threshold=APPROX_CONCAVITY, max_convex_hull=APPROX_MAX_PIECES,
                                seed=APPROX_SEED)  # fmt: skip
        _write_pieces(path, found)
    import trimesh

    pieces = tuple(trimesh.Trimesh(v, f).convex_hull for v, f in found)
    return ConvexPieces(pieces, False, f"{len(pieces)} approximate convex pieces (CoACD)")


def _coacd_key(mesh: trimesh.Trimesh) -> str:
    """The mesh's exact vertices and faces, with CoACD's version and settings: any
    change to one names another file."""
    settings = (importlib.metadata.version("coacd"), APPROX_CONCAVITY, APPROX_MAX_PIECES,
                APPROX_SEED)  # fmt: skip
    return _mesh_key(mesh, repr(settings))


def _mesh_key(mesh: trimesh.Trimesh, settings: str) -> str:
    h = hashlib.sha256(settings.encode())
    for a in (np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)):
        h.update(repr(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


_CODE: list[str] = []


def _cut_key(mesh: trimesh.Trimesh, nearly_convex_ratio: float) -> str:
    """The mesh, the settings, this module's source and the versions of the libraries
    cutting it: any change to one names another file."""
    if not _CODE:
        code = hashlib.sha256(Path(__file__).read_bytes())
        for dist in ("manifold3d", "trimesh", "numpy"):
            with contextlib.suppress(importlib.metadata.PackageNotFoundError):
                code.update(importlib.metadata.version(dist).encode())
        _CODE.append(code.hexdigest())
    return _mesh_key(mesh, repr((_CODE[0], nearly_convex_ratio)))


def _read_cut(path: Path) -> ConvexPieces | None:
    """The pieces kept at ``path`` (``_write_cut``); None when there are none."""
    try:
        with open_arrays(path) as data:
            note = bytes(data["note"]).decode()
            pieces = tuple(
                StoredMesh(data[f"v{i}"], data[f"f{i}"], data[f"n{i}"], bool(data[f"c{i}"]))
                for i in range(int(data["count"]))
            )
            return ConvexPieces(pieces, bool(data["exact"]), note)  # type: ignore[arg-type]
    except (OSError, ValueError, KeyError, UnicodeDecodeError):
        return None


def _write_cut(path: Path, cut: ConvexPieces) -> None:
    arrays: dict[str, Any] = {"count": np.array(len(cut.pieces)), "exact": np.array(cut.exact),
                              "note": np.frombuffer(cut.note.encode(), dtype=np.uint8)}  # fmt: skip
    for i, piece in enumerate(cut.pieces):
        arrays[f"v{i}"] = np.asarray(piece.vertices, dtype=np.float64)
        arrays[f"f{i}"] = np.asarray(piece.faces, dtype=np.int64)
        arrays[f"n{i}"] = np.asarray(piece.face_normals, dtype=np.float64)
        arrays[f"c{i}"] = np.array(bool(piece.is_watertight))
    save_arrays(path, arrays)


Pieces = list[tuple[np.ndarray, np.ndarray]]  # CoACD's pieces: (vertices, faces) each


def _read_pieces(path: Path) -> Pieces | None:
    """The pieces stored at ``path``; None when there are none, or they do not read."""
    try:
        with open_arrays(path) as data:
            n = int(data["count"])
            return [(data[f"v{i}"], data[f"f{i}"]) for i in range(n)]
    except (OSError, ValueError, KeyError):
        return None


def _write_pieces(path: Path, pieces: Pieces) -> None:
    """Store ``pieces`` at ``path`` (``save_arrays``)."""
    arrays: dict[str, Any] = {"count": np.array(len(pieces))}
    for i, (v, f) in enumerate(pieces):
        arrays[f"v{i}"], arrays[f"f{i}"] = np.asarray(v, float), np.asarray(f, np.int64)
    save_arrays(path, arrays)
