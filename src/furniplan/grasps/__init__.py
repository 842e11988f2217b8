"""Grasp search for the tools an arm carries, and the ``Grasp`` a plan stores
(``grasp``). Suction: where a cup's disc lies flat on a face (``grasps``,
``face_layouts``, ``face_regions``) and the tool fits (``suction_tool_fit``).
Parallel jaws: antipodal pairs (``antipodal`` and its ``jaw_*`` modules: pairs,
pad contact, the pads' compliance, friction, slides, clearance). How either
samples (``grasp_options``), either by tool (``tool_grasps``).

Import from the modules themselves: this package imports nothing, so reading a
plan back (which needs only ``Grasp``) loads none of the search.
"""
