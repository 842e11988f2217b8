"""The motion layer: conservative bounds of shapes, batched validity kernels,
the planner chains of an arm in joint space (``joint_path``) and of a part in
R3 or SE(3) (``part_path``), the one result both return (``MotionResult``), and
the time parameterisation of an arm's path by TOPP-RA (``timing``)."""
