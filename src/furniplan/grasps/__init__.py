"""Grasp search for the tools an arm carries, and the ``Grasp`` a plan stores
(``grasp``, with a search's ranked ``GraspCandidate``). Each tool's search is a
``GraspSearch`` (``search``): the vacuum cup's in ``suction/``, the parallel jaws' in
``jaws/``; ``tool_grasps`` gives a tool's. How either samples, and the holding model
both weigh a part by: ``grasp_options``.

This package imports nothing at import time, so reading a plan back (which needs
only ``Grasp``) loads none of the search.
"""
