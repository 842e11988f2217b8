"""Parts (each mesh in its own body frame), poses, contacts, collision."""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "Assembly": "furniplan.geometry.assembly",
    "MAX_COVER_BOXES": "furniplan.geometry.mesh_cover",
    "box_cover": "furniplan.geometry.mesh_cover",
    "build_part": "furniplan.geometry.build",
    "planar_faces": "furniplan.geometry.build",
    "bvh": "furniplan.geometry.coal_mesh",
    "eroded": "furniplan.geometry.coal_mesh",
    "transform3s": "furniplan.geometry.coal_mesh",
    "winding_numbers": "furniplan.geometry.coal_mesh",
    "CollisionWorld": "furniplan.geometry.collision",
    "ContactGraph": "furniplan.geometry.contacts",
    "Hole": "furniplan.geometry.holes",
    "analyse_contacts": "furniplan.geometry.contacts",
    "Part": "furniplan.geometry.part",
    "distance_to_convex": "furniplan.geometry.planar",
    "hull2d": "furniplan.geometry.planar",
    "minkowski_difference": "furniplan.geometry.planar",
    "rot_z": "furniplan.geometry.planar",
    "rot_z3": "furniplan.geometry.planar",
    "make_pose": "furniplan.geometry.poses",
    "translation_pose": "furniplan.geometry.poses",
    "StoredMesh": "furniplan.geometry.stored_mesh",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
