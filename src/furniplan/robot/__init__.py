"""The robots: UR arm models (``arm``), kinematics (``kinematics``), the collision
model (``arm_collision``), tools (``tool``, by name ``tool_specs``), reach without
planning (``reach_models``) and the workcell (``workcell``). Grasp search is
``furniplan.grasps``'s.

Import from the modules themselves: this package imports nothing, so a module
that needs only a tool does not load the numba kernels behind the collision model.
"""
