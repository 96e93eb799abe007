"""The unscented alternative to the EKF, through filterpy 2.0.0's ``UnscentedKalmanFilter``.

Same state, motion model and noise as :mod:`graspflow.fit.ekf`; the measurement function is the
compiled forward kinematics evaluated at 2n+1 Merwe scaled sigma points, so no Jacobian is needed.
About two orders of magnitude slower than the EKF (129 kinematics calls and filterpy's Python per frame
for the 32-joint hand), it is there to check the EKF's linearisation on short trials.
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from graspflow.fit.config import FilterConfig
from graspflow.fit.ekf import project_to_limits
from graspflow.fit.tracking import TrialFit, _initial_state
from graspflow.hand import kinematics as kin
from graspflow.hand.model import HandModel


def fit_trial_ukf(
    model: HandModel,
    positions: np.ndarray,
    rate_hz: float,
    free: np.ndarray,
    q_locked: np.ndarray,
    settings: FilterConfig,
) -> TrialFit:
    parent, kind, axis, fixed, seg, offset, sta_joint, sta, _ = model.arrays()
    T, n_points, _ = positions.shape
    n, dt = len(free), 1.0 / rate_hz
    lower, upper = model.tree.bounds()
    lower, upper = lower[free], upper[free]
    q_full = q_locked.astype(np.float64).copy()

    def hx(state, seen):
        q = q_full.copy()
        q[free] = state[:n]
        return kin.points_batch(q[None], parent, kind, axis, fixed, seg, offset, sta_joint, sta)[0][seen].ravel()

    def fx(state, dt):
        out = state.copy()
        out[:n] += dt * state[n:]
        return out

    points = MerweScaledSigmaPoints(2 * n, alpha=1e-3, beta=2.0, kappa=0.0)
    ukf = UnscentedKalmanFilter(dim_x=2 * n, dim_z=3 * n_points, dt=dt, hx=hx, fx=fx, points=points)
    ukf.x, ukf.P = _initial_state(model, positions, 0, free, q_full, settings)
    accel = settings.accel_variance(free)
    q = np.diag(accel)
    ukf.Q = np.block([[q * dt**4 / 4, q * dt**3 / 2], [q * dt**3 / 2, q * dt**2]])
    states = np.empty((T, 2 * n))
    covariances = np.empty((T, 2 * n, 2 * n))
    nis = np.full(T, np.nan)
    for t in range(T):
        ukf.predict()
        seen = np.isfinite(positions[t]).all(axis=1)
        if seen.any():
            z = positions[t][seen].ravel()
            ukf.update(z, R=np.eye(z.size) * settings.marker_sd_m**2, seen=seen)
            nis[t] = float(ukf.y @ np.linalg.solve(ukf.S, ukf.y)) / z.size
        ukf.x[:n] = np.clip(ukf.x[:n], lower, upper)
        states[t] = ukf.x
        covariances[t] = ukf.P
    if settings.smoother:
        # filterpy's unscented RTS smoother (the motion model is linear, so it is the textbook one).
        states, covariances, _ = ukf.rts_smoother(states, covariances)
        for t in range(T):
            states[t, :n] = project_to_limits(states[t, :n], covariances[t, :n, :n], lower, upper)
    variances = np.diagonal(covariances, axis1=1, axis2=2)[:, :n]
    q_all = np.tile(q_full, (T, 1))
    q_all[:, free] = states[:, :n]
    q_sd = np.zeros_like(q_all)
    q_sd[:, free] = np.sqrt(np.maximum(variances, 0.0))
    residual = np.linalg.norm(model.points(q_all) - positions, axis=2)
    rigid = np.array(model.layout.rigid_root)
    flags = (np.isfinite(positions).all(axis=2) & rigid).sum(axis=1) < settings.min_root_markers
    return TrialFit(q_all, q_sd, residual, nis, flags, [])
