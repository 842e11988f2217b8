"""The robots: UR arm models (``arm``), kinematics (``kinematics``), the collision
model (``arm_collision``), tools (``tool``), grasps (``grasp``, suction in
``grasps``, parallel jaws in ``antipodal`` and its ``jaw_*`` modules) and the
workcell (``workcell``).

Import from the modules themselves: this package imports nothing, so a module
that needs only ``Grasp`` (a plan read back) does not load the numba kernels
behind the collision model.
"""
