"""The vacuum cup's grasps: where its disc lies flat on a face (``cup_grasps``, over
the faces' flat regions ``face_regions`` and ranked spots ``face_layouts``), where the
tool fits (``tool_fit``), and whether the vacuum holds the part (``hold``)."""
