"""The motion layer: conservative bounds of shapes, batched validity kernels,
and the joint-space planner chain shared by both planning levels."""
