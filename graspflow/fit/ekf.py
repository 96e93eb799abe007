"""Extended Kalman filter over a whole movement, compiled with numba (seed 000, section 2).

State ``x = [q, q']``: the free joint angles (and palm pose coordinates) and their velocities,
constant-velocity motion with white acceleration noise. Measurement: the 3-D positions of the markers
seen in a frame; an occluded marker is simply absent from that frame's update.

Shapes (n = number of free joints, m = visible markers in the frame):

====  ============  =========================================================
x     (2n,)         state: angles/pose coordinates then their velocities
P     (2n, 2n)      state covariance, kept symmetric
F     (2n, 2n)      [[I, dt I], [0, I]]; applied block-wise, never formed
Q     (2n, 2n)      piecewise-constant white acceleration, variance accel_sd^2
H     (3m, 2n)      [J, 0], J the analytic marker Jacobian of the kinematics
R     (3m, 3m)      r^2 I
====  ============  =========================================================

The update is written in information form. With ``M = J^T R^-1 J`` (n x n) and ``w = J^T R^-1 y``:
``J^T S^-1 J = C = (I + M Pqq)^-1 M`` and ``J^T S^-1 y = (I + M Pqq)^-1 w`` (Woodbury), so
``P <- P - G C G^T`` and ``x <- x + G J^T S^-1 y`` with ``G = P[:, :n]``. This is algebraically the
textbook EKF update (tested against filterpy's ``ExtendedKalmanFilter`` to 1e-9) but costs
O(n^2 m + n^3) instead of O(n m^2 + m^3): with 25 markers m = 75 is more than twice n.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from graspflow.hand.kinematics import points_and_jacobian


@njit(cache=True)
def predict(x, P, dt, accel_var):
    """x <- F x, P <- F P F^T + Q, block by block (F = [[I, dt I], [0, I]])."""
    n = x.shape[0] // 2
    for i in range(n):
        x[i] += dt * x[n + i]
    # P = [[A, B], [B^T, D]] -> [[A + dt (B + B^T) + dt^2 D, B + dt D], [., D]]
    for i in range(n):
        for j in range(n):
            P[i, j] += dt * (P[i, n + j] + P[n + i, j]) + dt * dt * P[n + i, n + j]
    for i in range(n):
        for j in range(n):
            P[i, n + j] += dt * P[n + i, n + j]
            P[n + j, i] = P[i, n + j]
    q4, q3, q2 = dt**4 / 4.0, dt**3 / 2.0, dt * dt
    for i in range(n):
        P[i, i] += accel_var[i] * q4
        P[i, n + i] += accel_var[i] * q3
        P[n + i, i] += accel_var[i] * q3
        P[n + i, n + i] += accel_var[i] * q2


@njit(cache=True)
def update(x, P, J, y, r2):
    """Information-form EKF update with residual y (3m,) and Jacobian J (3m, n). Returns y^T S^-1 y."""
    n = J.shape[1]
    M = J.T @ J / r2
    w = J.T @ y / r2
    Pqq = np.ascontiguousarray(P[:n, :n])
    # One factorisation for both: C = (I + M Pqq)^-1 M and g = (I + M Pqq)^-1 w = J^T S^-1 y.
    rhs = np.empty((n, n + 1))
    rhs[:, :n] = M
    rhs[:, n] = w
    sol = np.linalg.solve(np.eye(n) + M @ Pqq, rhs)
    C = 0.5 * (sol[:, :n] + sol[:, :n].T)
    g = np.ascontiguousarray(sol[:, n])
    G = np.ascontiguousarray(P[:, :n])
    x += G @ g
    P -= (G @ C) @ G.T
    # Symmetrise: the subtraction leaves round-off asymmetry that would grow over 10^5 frames.
    for i in range(P.shape[0]):
        for j in range(i + 1, P.shape[0]):
            s = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = s
            P[j, i] = s
    return (y @ y) / r2 - w @ (Pqq @ g)


@njit(cache=True)
def run_filter(
    Z,
    visible,
    q_full,
    free,
    x,
    P,
    dt,
    accel_var,
    r2,
    lower,
    upper,
    gate,
    min_root,
    rigid_root,
    parent,
    kind,
    axis,
    fixed,
    seg,
    offset,
    sta_joint,
    sta,
    ancestors,
    store_covariance,
    x_filt,
    P_filt,
    x_pred,
    P_pred,
    nis,
    n_seen,
    flags,
):
    """Filter frames 0..T-1 in place. Returns the frame where the innovation gate failed, or -1.

    Z (T, p, 3) marker positions; visible (T, p) bool; q_full (n_joints,) values of locked joints;
    free (n,) tree indices of the free joints; flags[t] = 1 when fewer than ``min_root`` markers
    fix the palm pose in frame t (the pose then follows the motion model only).
    """
    T = Z.shape[0]
    n = free.shape[0]
    n_points = Z.shape[1]
    bad_run = 0
    for t in range(T):
        predict(x, P, dt, accel_var)
        if store_covariance:
            x_pred[t] = x
            P_pred[t] = P
        for i in range(n):
            q_full[free[i]] = x[i]
        points, jac = points_and_jacobian(q_full, parent, kind, axis, fixed, seg, offset, sta_joint, sta, ancestors)
        m = 0
        roots = 0
        for p in range(n_points):
            if visible[t, p]:
                m += 1
                if rigid_root[p]:
                    roots += 1
        n_seen[t] = m
        flags[t] = 1 if roots < min_root else 0
        if m > 0:
            J = np.empty((3 * m, n))
            y = np.empty(3 * m)
            k = 0
            for p in range(n_points):
                if not visible[t, p]:
                    continue
                for a in range(3):
                    y[3 * k + a] = Z[t, p, a] - points[p, a]
                    for i in range(n):
                        J[3 * k + a, i] = jac[3 * p + a, free[i]]
                k += 1
            d2 = update(x, P, J, y, r2)
            nis[t] = d2 / (3 * m)
            if nis[t] > gate:
                bad_run += 1
            else:
                bad_run = 0
        else:
            nis[t] = np.nan
        # Joint limits: clamp the angle and stop its velocity where it would leave the range.
        for i in range(n):
            if x[i] < lower[i]:
                x[i] = lower[i]
                if x[n + i] < 0:
                    x[n + i] = 0.0
            elif x[i] > upper[i]:
                x[i] = upper[i]
                if x[n + i] > 0:
                    x[n + i] = 0.0
        x_filt[t] = x
        if store_covariance:
            P_filt[t] = P
        else:
            for i in range(n):
                P_filt[t, i, i] = P[i, i]
        if bad_run >= 10:
            return t
    return -1


@njit(cache=True)
def rts_smooth(x_filt, P_filt, x_pred, P_pred, dt, lower, upper):
    """Rauch-Tung-Striebel smoother for the constant-velocity model (x_pred/P_pred at t are the
    predictions for frame t). Returns smoothed states and the diagonal of their covariance."""
    T, dim = x_filt.shape
    n = dim // 2
    F = np.eye(dim)
    for i in range(n):
        F[i, n + i] = dt
    xs = x_filt.copy()
    var = np.empty((T, dim))
    Ps = P_filt[T - 1].copy()
    for i in range(dim):
        var[T - 1, i] = Ps[i, i]
    for t in range(T - 2, -1, -1):
        # A = P_f F^T P_p^-1, solved as P_p A^T = F P_f (both symmetric).
        A = np.linalg.solve(P_pred[t + 1], F @ P_filt[t]).T
        xs[t] = x_filt[t] + A @ (xs[t + 1] - x_pred[t + 1])
        Ps = P_filt[t] + A @ (Ps - P_pred[t + 1]) @ A.T
        for i in range(n):
            xs[t, i] = min(max(xs[t, i], lower[i]), upper[i])
        for i in range(dim):
            var[t, i] = Ps[i, i]
    return xs, var
