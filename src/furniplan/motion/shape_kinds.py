"""The kinds of primitive shapes the kernels test (``primitives``), apart from the
kernels, so that describing a shape (``robot.link_shapes``) loads no numba."""

CAPSULE, CYLINDER, BOX = 0, 1, 2
