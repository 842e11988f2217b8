"""Grasp search for the tools an arm carries, and the ``Grasp`` a plan stores
(``grasp``, with a search's ranked ``GraspCandidate``). Each tool's search is a
``GraspSearch`` (``search``): the vacuum cup's in ``suction/``, the parallel jaws' in
``jaws/``; ``tool_grasps`` gives a tool's. How either samples, and the holding model
both weigh a part by: ``grasp_options``.

Each of its names loads its module on first use, so reading a plan back (which
needs only ``Grasp``) loads none of the search.
"""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "Grasp": "furniplan.grasps.grasp",
    "GraspCandidate": "furniplan.grasps.grasp",
    "CupSpots": "furniplan.grasps.grasp_options",
    "Friction": "furniplan.grasps.grasp_options",
    "GraspOptions": "furniplan.grasps.grasp_options",
    "antipodal_candidates": "furniplan.grasps.jaws.antipodal",
    "explain_no_antipodal": "furniplan.grasps.jaws.antipodal",
    "explain_no_antipodal_proof": "furniplan.grasps.jaws.antipodal",
    "pad_patches": "furniplan.grasps.jaws.contact",
    "square_at_tcp": "furniplan.grasps.jaws.contact",
    "slant_grip_n": "furniplan.grasps.jaws.friction",
    "MIN_OVERLAP_M": "furniplan.grasps.jaws.pads",
    "PAD_COMPLIANCE_M": "furniplan.grasps.jaws.pads",
    "max_slant_deg": "furniplan.grasps.jaws.pads",
    "antipodal_pairs": "furniplan.grasps.jaws.pairs",
    "segment_first_hits": "furniplan.grasps.jaws.segment_kernel",
    "WORK": "furniplan.grasps.jaws.search",
    "explain_no_grasp": "furniplan.grasps.suction.cup_grasps",
    "exposed_faces": "furniplan.grasps.suction.cup_grasps",
    "grasp_candidates": "furniplan.grasps.suction.cup_grasps",
    "face_region": "furniplan.grasps.suction.face_regions",
    "region_clearance": "furniplan.grasps.suction.face_regions",
    "region_grid": "furniplan.grasps.suction.face_regions",
    "widest_disc_m": "furniplan.grasps.suction.face_regions",
    "CarriedPart": "furniplan.grasps.suction.hold",
    "G_M_S2": "furniplan.grasps.suction.hold",
    "SuctionHold": "furniplan.grasps.suction.hold",
    "cup_load": "furniplan.grasps.suction.hold",
    "cup_loads": "furniplan.grasps.suction.hold",
    "path_loads": "furniplan.grasps.suction.hold",
    "ToolCheck": "furniplan.grasps.suction.tool_fit",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
