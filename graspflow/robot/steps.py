"""Damped projected Gauss-Newton steps for the tip solvers (:mod:`graspflow.robot.retarget`).

A coordinate at a limit whose gradient points outward is held there for the step (Bertsekas' projected
Newton method). For the batched digit solver (:mod:`graspflow.robot.digit_steps`) a held or padding
coordinate gets a stiff diagonal instead of being taken out, so that every digit of every posture keeps
one fixed-size system; those small symmetric positive definite systems are solved by a compiled Cholesky.
"""

from __future__ import annotations

import numpy as np
from numba import njit

HELD_STIFFNESS = 1e12  # the diagonal that holds a coordinate at its limit for one step


class DigitBlocks:
    """Each digit's free coordinates as one row of a zero-padded (n_digits, K) layout, for solving
    the digits' independent least-squares problems side by side."""

    def __init__(self, digit_coordinates, free, lower, upper):
        position = {int(c): k for k, c in enumerate(free)}
        columns = [[position[int(c)] for c in coords if int(c) in position] for coords in digit_coordinates]
        n, width = len(columns), max(1, max(len(c) for c in columns))
        self.index = np.full((n, width), len(free))  # len(free): the padding column
        for d, cols in enumerate(columns):
            self.index[d, : len(cols)] = cols
        self.rows = np.arange(n)[:, None]
        self.real = self.index < len(free)
        self.index_or_zero = np.where(self.real, self.index, 0)
        self.coordinates = np.asarray(free)[self.index[self.real]]  # row-major order of the real cells
        self.lower = np.where(self.real, np.append(lower, 0.0)[self.index], 0.0)
        self.upper = np.where(self.real, np.append(upper, 0.0)[self.index], 0.0)


@njit(cache=True)
def cholesky_solve(systems, rhs):  # pragma: no cover - compiled
    """Solutions (count, K) of the symmetric positive definite systems ``systems`` (count, K, K) with right-hand
    sides ``rhs`` (count, K), by Cholesky: for the 4 x 4 systems of one posture's digits numpy's per-call
    overhead would be most of the cost."""
    count, k = rhs.shape
    out = np.empty((count, k))
    lower = np.empty((k, k))
    y = np.empty(k)
    for m in range(count):
        a = systems[m]
        for i in range(k):
            for j in range(i + 1):
                total = a[i, j]
                for p in range(j):
                    total -= lower[i, p] * lower[j, p]
                if i == j:
                    lower[i, i] = np.sqrt(total)
                else:
                    lower[i, j] = total / lower[j, j]
        for i in range(k):
            total = rhs[m, i]
            for p in range(i):
                total -= lower[i, p] * y[p]
            y[i] = total / lower[i, i]
        for i in range(k - 1, -1, -1):
            total = y[i]
            for p in range(i + 1, k):
                total -= lower[p, i] * out[m, p]
            out[m, i] = total / lower[i, i]
    return out


def bounded_step(hessian, gradient, damping, q, lower, upper) -> np.ndarray:
    """The damped Gauss-Newton step, with joints at a limit that it pushes outward held at that limit."""
    n = len(q)
    held = np.zeros(n, dtype=bool)
    step = np.zeros(n)
    for _ in range(3):
        keep = ~held
        h = hessian[np.ix_(keep, keep)] + damping * np.eye(int(keep.sum()))
        step[:] = 0.0
        step[keep] = -np.linalg.solve(h, gradient[keep])
        outward = ((q <= lower + 1e-12) & (step < 0)) | ((q >= upper - 1e-12) & (step > 0))
        if not np.any(outward & keep):
            break
        held |= outward
    return step
