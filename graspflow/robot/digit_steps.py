"""One Levenberg-Marquardt iteration of the batched digit solver (:meth:`TipSolver._solve_digits`), compiled.

Each digit of each posture is its own small least-squares problem (n_postures x n_digits of them, K
coordinates each, zero-padded). The kinematics run in MuJoCo between the two halves of an iteration:
:func:`propose` turns each digit's residual and Jacobian into a damped projected Gauss-Newton step and
its trial coordinates, :func:`judge` accepts or rejects each trial. Compiled, because a warm-started frame is
one posture of 4 x 4 systems, on which numpy's per-call overhead would be most of the solver's time.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from graspflow.robot.steps import HELD_STIFFNESS, cholesky_solve


@njit(cache=True)
def propose(jac, residual, zb, anchor, mu, damping, done, cost, real, lower, upper, settle):  # pragma: no cover
    """Steps and trial coordinates of the digits not ``done`` (in place: ``done`` also marks the digits whose
    Gauss-Newton model promises less than ``settle`` of their cost). Returns (trial (B, D, K), step (B, D, K),
    whether any digit still moves). A posture none of whose digits moves is left alone, as are done digits.

    jac (B, D, 3, K), residual (B, D, 3), zb and anchor (B, D, K) (anchor used only where mu > 0), damping,
    done and cost (B, D), real, lower and upper (D, K)."""
    batch, digits, width = zb.shape
    trial = zb.copy()
    step = np.zeros_like(zb)
    system = np.empty((1, width, width))
    rhs = np.empty((1, width))
    gradient = np.empty(width)
    hessian = np.empty((width, width))
    any_moving = False
    for b in range(batch):
        moving = False
        for d in range(digits):
            if not done[b, d]:
                moving = True
        if not moving:
            continue
        for d in range(digits):
            for i in range(width):
                total = 0.0
                for c in range(3):
                    total += jac[b, d, c, i] * residual[b, d, c]
                gradient[i] = total
                for j in range(width):
                    total = 0.0
                    for c in range(3):
                        total += jac[b, d, c, i] * jac[b, d, c, j]
                    hessian[i, j] = total
            if mu:
                for i in range(width):
                    gradient[i] += mu * (zb[b, d, i] - anchor[b, d, i])
                    if real[d, i]:
                        hessian[i, i] += mu
            # a coordinate at a limit whose gradient points outward is held there for this step, by a stiff
            # diagonal and no gradient, as the padding is: every digit keeps one K x K system
            for i in range(width):
                z = zb[b, d, i]
                held = (z <= lower[d, i] + 1e-12 and gradient[i] > 0) or (z >= upper[d, i] - 1e-12 and gradient[i] < 0)
                for j in range(width):
                    system[0, i, j] = hessian[i, j]
                system[0, i, i] += damping[b, d] + (HELD_STIFFNESS if held or not real[d, i] else 0.0)
                rhs[0, i] = 0.0 if held else gradient[i]
            solved = cholesky_solve(system, rhs)
            promised = 0.0
            for i in range(width):
                curvature = 0.0
                for j in range(width):
                    curvature += hessian[i, j] * -solved[0, j]
                promised -= -solved[0, i] * (gradient[i] + 0.5 * curvature)
            if promised <= settle * cost[b, d]:
                done[b, d] = True
            if done[b, d]:
                continue
            any_moving = True
            for i in range(width):
                step[b, d, i] = -solved[0, i]
                if real[d, i]:
                    trial[b, d, i] = min(max(zb[b, d, i] + step[b, d, i], lower[d, i]), upper[d, i])
                else:
                    trial[b, d, i] = 0.0
    return trial, step, any_moving


@njit(cache=True)
def judge(
    trial, step, trial_positions, trial_jac, targets, weights, anchor, mu, settle, zb, positions, jac, residual, cost,
    damping, done,
):  # fmt: skip  # pragma: no cover
    """Accept each moving digit's trial where it lowers the digit's cost (in place: coordinates, tips,
    Jacobian, residual, cost and a damping divided by 3), else raise its damping 4x; a digit is done once
    an accepted step is tiny or gains at most ``settle`` of the new cost, or its damping passes 1e2."""
    batch, digits, width = zb.shape
    for b in range(batch):
        for d in range(digits):
            if done[b, d]:
                continue
            trial_cost = 0.0
            for c in range(3):
                r = weights[d] * (trial_positions[b, d, c] - targets[b, d, c])
                trial_cost += r * r
            if mu:
                for i in range(width):
                    trial_cost += mu * (trial[b, d, i] - anchor[b, d, i]) ** 2
            if trial_cost < cost[b, d]:
                gain = cost[b, d] - trial_cost
                largest = 0.0
                for i in range(width):
                    zb[b, d, i] = trial[b, d, i]
                    largest = max(largest, abs(step[b, d, i]))
                    for c in range(3):
                        jac[b, d, c, i] = trial_jac[b, d, c, i]
                for c in range(3):
                    positions[b, d, c] = trial_positions[b, d, c]
                    residual[b, d, c] = weights[d] * (trial_positions[b, d, c] - targets[b, d, c])
                cost[b, d] = trial_cost
                damping[b, d] = max(damping[b, d] / 3.0, 1e-12)
                if largest < 1e-9 or gain <= settle * trial_cost:
                    done[b, d] = True
            else:
                damping[b, d] *= 4.0
            if damping[b, d] > 1e2:
                done[b, d] = True


def load_kernels(digits: int, width: int) -> None:
    """Compile (or load from numba's cache) both halves for these array types now, not in a first solve."""
    zb, per_digit = np.zeros((0, digits, width)), np.zeros((0, digits))
    real, bounds = np.ones((digits, width), dtype=np.bool_), np.zeros((digits, width))
    sites, jac, done = np.zeros((0, digits, 3)), np.zeros((0, digits, 3, width)), np.zeros((0, digits), dtype=np.bool_)
    trial, step, _ = propose(jac, sites, zb, zb, 0.0, per_digit, done, per_digit, real, bounds, bounds, 0.0)
    judge(
        trial, step, sites, jac, sites, np.ones(digits), zb, 0.0, 0.0, zb, sites, jac, sites, per_digit, per_digit, done
    )
