"""Where a part waits on the floor to be picked: how it rests stable with the
tool's way in free (``resting``), the staging poses on a ``StagingFloor``
(``staging``) within the arms' limits (``staging_limits``), and the
``--staging`` file (``staging_file``).
"""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "distance_to_convex": "furniplan.staging.convex_distance",
    "GAP_M": "furniplan.staging.rack",
    "MAX_LEAN_DEG": "furniplan.staging.rack",
    "MAX_WALL_M": "furniplan.staging.rack",
    "Rack": "furniplan.staging.rack",
    "rack_for": "furniplan.staging.rack",
    "rack_obstacles": "furniplan.staging.rack",
    "MIN_TIP_DEG": "furniplan.staging.resting",
    "NeedsFixture": "furniplan.staging.resting",
    "rest_tip_deg": "furniplan.staging.resting",
    "rotation_between": "furniplan.staging.resting",
    "stability": "furniplan.staging.resting",
    "support_of": "furniplan.staging.resting",
    "tip_angle_deg": "furniplan.staging.resting",
    "tool_points_part": "furniplan.staging.resting",
    "tool_resting_rotation": "furniplan.staging.resting",
    "part_rack": "furniplan.staging.staged_rest",
    "resting_rotation": "furniplan.staging.staged_rest",
    "stage_parts": "furniplan.staging.staging",
    "staging_height_problem": "furniplan.staging.reach_spots",
    "load_staging": "furniplan.staging.staging_file",
    "save_staging": "furniplan.staging.staging_file",
    "StagingFloor": "furniplan.staging.staging_limits",
    "OVERHANG_INSET_M": "furniplan.staging.support",
    "Support": "furniplan.staging.support",
    "StagingLimits": "furniplan.staging.staging_limits",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
