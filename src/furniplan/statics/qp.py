"""The least weighted squares of forces in equilibrium, some of them pressing only.

``min ½ Σ c_i x_i²`` subject to ``A x = b`` and ``x_i >= 0`` where ``pressing[i]``: a
strictly convex program with few rows (six per free part) and many unknowns. Its dual is
unconstrained in the rows' multipliers y, with ``x_i = max(0, a_i·y) / c_i`` (no max for
the others), and is solved by Newton's method on the pieces where the same unknowns press
(semismooth Newton, with a backtracking line search): each step is one small linear solve
however many unknowns there are.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

_MAX_STEPS = 100


def least_squares_forces(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    cost: NDArray[np.float64],
    pressing: NDArray[np.bool_],
) -> NDArray[np.float64] | None:
    """(n,) the solution for (r, n) ``A``, (r,) ``b``, (n,) positive ``cost`` and the (n,)
    ``pressing`` mask; None when the rows cannot be met (or Newton does not converge)."""
    inverse = 1.0 / cost
    y = np.zeros(len(b))
    tol = 1e-6 * max(1.0, float(np.abs(b).max()))  # as HiGHS meets its rows
    ridge = 1e-12 * float(((A * A) @ inverse).max(initial=1.0))

    def primal(y: NDArray[np.float64]) -> NDArray[np.float64]:
        s = A.T @ y
        return np.where(pressing, np.maximum(s, 0.0), s) * inverse

    def dual(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
        return float(b @ y - 0.5 * (cost * x * x).sum())

    x = primal(y)
    for step_number in range(_MAX_STEPS):
        gradient = b - A @ x
        residual = float(np.abs(gradient).max())
        if residual <= tol:
            return x
        # The first step takes every unknown as free: from y = 0 none presses, and a step
        # on the free ones alone is far too long.
        active = ~pressing | (A.T @ y > 0.0) | (step_number == 0)
        H = (A[:, active] * inverse[active]) @ A[:, active].T
        step = np.linalg.solve(H + ridge * np.eye(len(b)), gradient)
        value, t = dual(x, y), 1.0
        while t > 1e-12:
            trial = primal(y + t * step)
            # Near the optimum the dual's gain drowns in rounding: the rows' residual decides.
            rises = dual(trial, y + t * step) >= value + 1e-4 * t * float(gradient @ step)
            if rises or float(np.abs(b - A @ trial).max()) < 0.5 * residual:
                break
            t *= 0.5
        y = y + t * step
        x = primal(y)
    return None
