"""Independent checkers: verify furniplan's outputs without using its own code paths."""
