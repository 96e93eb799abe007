"""Extended Kalman filter over a whole movement, compiled with numba (the eigenspaces paper, section 2).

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
    """Information-form EKF update with residual y (3m,) and Jacobian J (3m, n).

    Returns ``(y^T S^-1 y, C, g)`` with ``C = J^T S^-1 J`` and ``g = J^T S^-1 y``: all the smoother
    needs to know of this frame's measurement."""
    n = J.shape[1]
    C = np.empty((n, n))
    g = np.empty(n)
    d2 = update_into(x, P, J, y, r2, C, g, np.empty((n, n + 1)))
    return d2, C, g


@njit(cache=True)
def update_into(x, P, J, y, r2, C, g, rhs):
    """:func:`update` writing C and g into the given arrays; ``rhs`` (n, n + 1) is scratch space."""
    n = J.shape[1]
    dim = P.shape[0]
    M = J.T @ J / r2
    w = J.T @ y / r2
    Pqq = np.ascontiguousarray(P[:n, :n])
    # One factorisation for both: C = (I + M Pqq)^-1 M and g = (I + M Pqq)^-1 w = J^T S^-1 y.
    rhs[:, :n] = M
    rhs[:, n] = w
    sol = np.linalg.solve(np.eye(n) + M @ Pqq, rhs)
    for i in range(n):
        g[i] = sol[i, n]
        for j in range(n):
            C[i, j] = 0.5 * (sol[i, j] + sol[j, i])
    G = np.ascontiguousarray(P[:, :n])
    x += G @ g
    GCG = (G @ C) @ G.T
    # P <- P - G C G^T, symmetrised in the same pass: the subtraction leaves round-off asymmetry that
    # would grow over 10^5 frames.
    for i in range(dim):
        P[i, i] -= GCG[i, i]
        for j in range(i + 1, dim):
            s = 0.5 * ((P[i, j] - GCG[i, j]) + (P[j, i] - GCG[j, i]))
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
    coupled,
    coupling_ratio,
    coupling_scale,
    store_for_smoother,
    x_filt,
    var_filt,
    x_pred,
    P_pred,
    gain_C,
    gain_g,
    nis,
    n_seen,
    flags,
):
    """Filter frames 0..T-1 in place. Returns the frame where the innovation gate failed, or -1.

    Z (T, p, 3) marker positions; visible (T, p) bool; q_full (n_joints,) values of locked joints;
    free (n,) tree indices of the free joints; flags[t] = 1 when fewer than ``min_root`` markers
    fix the palm pose in frame t (the pose then follows the motion model only). ``var_filt`` gets
    the angles' variances (the diagonal of P's angle block); with ``store_for_smoother`` the
    predictions and each update's (C, g) are kept for :func:`smooth`.

    ``coupled`` (K, 2) holds state indices (distal, proximal) of joint pairs with a soft coupling
    prior ``distal = ratio * proximal`` (the DIP-PIP coupling of the fingers): each is one more
    measurement row, of standard deviation ``sqrt(r2) / coupling_scale``, in every frame.
    """
    T = Z.shape[0]
    n = free.shape[0]
    n_points = Z.shape[1]
    bad_run = 0
    state_lower = np.full(2 * n, -np.inf)
    state_upper = np.full(2 * n, np.inf)
    state_lower[:n] = lower
    state_upper[:n] = upper
    K = coupled.shape[0]
    # Work arrays of the update, allocated once: a frame with m markers seen uses J's first 3m + K rows.
    J_all = np.empty((3 * n_points + K, n))
    y_all = np.empty(3 * n_points + K)
    C = np.empty((n, n))
    g = np.empty(n)
    work = np.empty((n, n + 1))
    for t in range(T):
        predict(x, P, dt, accel_var)
        if store_for_smoother:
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
            J = J_all[: 3 * m + K]
            y = y_all[: 3 * m + K]
            for c in range(K):
                a, b = coupled[c, 0], coupled[c, 1]
                J[3 * m + c, :] = 0.0
                J[3 * m + c, a] = coupling_scale
                J[3 * m + c, b] = -coupling_ratio[c] * coupling_scale
                y[3 * m + c] = -coupling_scale * (x[a] - coupling_ratio[c] * x[b])
            k = 0
            for p in range(n_points):
                if not visible[t, p]:
                    continue
                for a in range(3):
                    y[3 * k + a] = Z[t, p, a] - points[p, a]
                    for i in range(n):
                        J[3 * k + a, i] = jac[3 * p + a, free[i]]
                k += 1
            d2 = update_into(x, P, J, y, r2, C, g, work)
            if store_for_smoother:
                gain_C[t] = C
                gain_g[t] = g
            nis[t] = d2 / (3 * m + K)
            if nis[t] > gate:
                bad_run += 1
            else:
                bad_run = 0
        else:
            nis[t] = np.nan
            if store_for_smoother:
                gain_C[t] = 0.0
                gain_g[t] = 0.0
        # Joint limits: a state past them is projected back in the metric of its covariance, so the
        # angles and velocities correlated with the violating angle move with it (clamping the PIP alone
        # leaves the MCP and DIP where they compensated for it: a wrong posture the limit then holds).
        for i in range(n):
            if x[i] < lower[i] or x[i] > upper[i]:
                x[:] = project_to_limits(x, P, state_lower, state_upper)
                break
        x_filt[t] = x
        for i in range(n):
            var_filt[t, i] = P[i, i]
        if bad_run >= 10:
            return t
    return -1


@njit(cache=True)
def smooth(x_filt, x_pred, P_pred, gain_C, gain_g, dt, lower, upper):
    """Rauch-Tung-Striebel smoothing of one filter run's states, in the adjoint (Bryson-Frazier) form.

    The RTS gain A_t = P_f F^T P_p(t+1)^-1 needs a 2n x 2n factorisation per frame. With the adjoint
    lambda_t = F^T P_p(t+1)^-1 (x_p(t+1) - x_s(t+1)) the same smoothed states follow from what each
    update already computed (C = J^T S^-1 J, g = J^T S^-1 y), in O(n^2) per frame:

        x_s(t)       = x_f(t) - P_f(t) lambda_t,      P_f = P_p - G C G^T,  G = P_p[:, :n]
        mu_t         = lambda_t - E (g + C G^T lambda_t) - P_p^-1 c_t
        lambda_{t-1} = F^T mu_t

    (E: the first n coordinates, the angles; c_t: the change the projection onto the joint limits made
    to x_f, so a solve happens only on frames that reached a limit.) The adjoint's information matrix,
    which would give the smoothed covariances the same way, is numerically unstable here (its error
    grows about 3x per frame at 480 Hz), so covariances are not smoothed. Returns the smoothed states, with angles that
    left their limits projected back (:func:`project_to_limits`).
    """
    T, dim = x_filt.shape
    n = dim // 2
    xs = np.empty_like(x_filt)
    lam = np.zeros(dim)
    for t in range(T - 1, -1, -1):
        Pp = P_pred[t]
        G = np.ascontiguousarray(Pp[:, :n])
        g = gain_g[t]
        CGl = gain_C[t] @ (G.T @ lam)
        xs[t] = x_filt[t] - (Pp @ lam - G @ CGl)
        mu = lam.copy()
        mu[:n] -= g + CGl
        limited = x_filt[t] - (x_pred[t] + G @ g)
        if np.abs(limited).max() > 0.0:
            mu -= np.linalg.solve(Pp, limited)
        for i in range(n):
            lam[i] = mu[i]
            lam[n + i] = dt * mu[i] + mu[n + i]
        for i in range(n):
            if xs[t, i] < lower[i] or xs[t, i] > upper[i]:
                Pqq = np.ascontiguousarray(Pp[:n, :n])
                xs[t, :n] = project_to_limits(xs[t, :n], Pqq - Pqq @ gain_C[t] @ Pqq, lower, upper)
                break
    return xs


@njit(cache=True)
def project_to_limits(q, S, lower, upper):
    """The point within the limits nearest to ``q`` in the metric S^-1 (S: q's covariance).

    Clamping one angle would leave the angles correlated with it where they were (on a tip marker,
    the DIP pushed past its limit had made the PIP compensate); moving them along S's correlations
    keeps the posture consistent with the markers (estimate projection: the equality-constrained
    Kalman estimate on the active limits). Solved exactly as a box-constrained quadratic program by a
    primal active-set method (Nocedal and Wright, Algorithm 16.3), started from the clipped point.
    With the working set A held at its bounds b, the nearest point is q - S[:, A] S[A, A]^-1 (q_A - b);
    the gradient of the objective there is -mu on A (mu = S[A, A]^-1 (q_A - b)) and zero elsewhere, so
    a bound stays in A only while its multiplier points outwards (mu < 0 at a lower bound).
    """
    n = q.shape[0]
    x = np.minimum(np.maximum(q, lower), upper)
    working = x != q
    if not working.any():
        return x
    for _ in range(4 * n + 10):
        active = np.flatnonzero(working)
        target = q.copy()
        mu = np.zeros(0)
        if active.size:
            S_aa = np.empty((active.size, active.size))
            S_xa = np.empty((n, active.size))
            for a in range(active.size):
                for b in range(active.size):
                    S_aa[a, b] = S[active[a], active[b]]
                for i in range(n):
                    S_xa[i, a] = S[i, active[a]]
            mu = np.linalg.solve(S_aa, q[active] - x[active])
            target = q - S_xa @ mu
            for a in range(active.size):
                target[active[a]] = x[active[a]]  # exact, against round-off
        step = target - x
        if np.abs(step).max() <= 1e-14:
            # At the working set's optimum: release the bound whose multiplier points inwards most.
            worst, release = 1e-12, -1
            for a in range(active.size):
                i = active[a]
                inward = mu[a] if x[i] <= lower[i] else -mu[a]
                if inward > worst:
                    worst, release = inward, a
            if release < 0:
                break
            working[active[release]] = False
            continue
        # Move towards the optimum until the first bound of a free coordinate blocks the way.
        alpha, blocking = 1.0, -1
        for i in range(n):
            if working[i] or step[i] == 0.0:
                continue
            room = (upper[i] - x[i]) / step[i] if step[i] > 0 else (lower[i] - x[i]) / step[i]
            if room < alpha:
                alpha, blocking = room, i
        x = x + alpha * step
        if blocking >= 0:
            x[blocking] = upper[blocking] if step[blocking] > 0 else lower[blocking]
            working[blocking] = True
    return np.minimum(np.maximum(x, lower), upper)
