"""Identification of one trial's movement with the EKF (the eigenspaces paper: "keeping constant the calibration
data, an identification with an Extended Kalman Filter is performed on the whole movement data"),
with re-initialisation after a divergence and an optional Rauch-Tung-Striebel smoother."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspflow.fit import ekf
from graspflow.fit.config import FilterConfig
from graspflow.fit.ik import initial_posture
from graspflow.hand.model import HandModel


@dataclass
class TrialFit:
    """Per-frame results of one trial, in tree order."""

    q: np.ndarray  # (T, n_joints)
    q_sd: np.ndarray  # (T, n_joints), zero for locked joints
    residual_m: np.ndarray  # (T, n_points) distance marker - model, NaN where unseen
    nis: np.ndarray  # (T,) normalised innovation squared
    pose_unobserved: np.ndarray  # (T,) bool
    reinitialised_at: list[int] = field(default_factory=list)


def fit_trial(
    model: HandModel,
    positions: np.ndarray,
    rate_hz: float,
    free: np.ndarray,
    q_locked: np.ndarray,
    settings: FilterConfig,
) -> TrialFit:
    """Run the EKF (and smoother) over one trial of marker positions (T, n_points, 3)."""
    arrays = model.arrays()
    T = positions.shape[0]
    n = len(free)
    dt = 1.0 / rate_hz
    visible = np.isfinite(positions).all(axis=2)
    Z = np.nan_to_num(positions)
    lower, upper = model.tree.bounds()
    lower, upper = lower[free], upper[free]
    accel = settings.accel_variance(free)
    rigid = np.array(model.layout.rigid_root)
    coupled, ratio, scale = _coupling(model, free, settings)
    store = settings.smoother
    x_filt = np.empty((T, 2 * n))
    var_filt = np.empty((T, n))
    # What the smoother needs of each frame (about 40 kB at n = 32); a 1-frame dummy without it.
    kept = T if store else 1
    x_pred = np.empty((kept, 2 * n))
    P_pred = np.empty((kept, 2 * n, 2 * n))
    gain_C = np.empty((kept, n, n))
    gain_g = np.empty((kept, n))
    nis = np.full(T, np.nan)
    n_seen = np.zeros(T, dtype=np.int64)
    flags = np.zeros(T, dtype=np.int64)
    q_full = q_locked.astype(np.float64).copy()
    reinit: list[int] = []
    start = 0
    while start < T:
        x, P = _initial_state(model, positions, start, free, q_full, settings)
        sub = slice(start, T)
        kept_sub = sub if store else slice(0, 1)
        failed = ekf.run_filter(
            Z[sub],
            visible[sub],
            q_full,
            free,
            x,
            P,
            dt,
            accel,
            settings.marker_sd_m**2,
            lower,
            upper,
            settings.gate,
            settings.min_root_markers,
            rigid,
            *arrays,
            coupled,
            ratio,
            scale,
            store,
            x_filt[sub],
            var_filt[sub],
            x_pred[kept_sub],
            P_pred[kept_sub],
            gain_C[kept_sub],
            gain_g[kept_sub],
            nis[sub],
            n_seen[sub],
            flags[sub],
        )
        if failed < 0:
            break
        # Divergence: restart from a static fit a little after the frame where the gate failed.
        start = start + failed + 1
        reinit.append(start)
    states = x_filt  # smoothed in place, one filter run at a time, when the smoother is on
    if store:
        # Each run of the filter (between restarts) is one unbroken prediction chain: smooth each.
        for a, b in zip([0, *reinit], [*reinit, T], strict=True):
            states[a:b] = ekf.smooth(x_filt[a:b], x_pred[a:b], P_pred[a:b], gain_C[a:b], gain_g[a:b], dt, lower, upper)
    q = np.tile(q_full, (T, 1))
    q[:, free] = states[:, :n]
    q_sd = np.zeros(q.shape, dtype=np.float32)  # uncertainties need no double precision
    q_sd[:, free] = np.sqrt(np.maximum(var_filt, 0.0))
    residual = np.linalg.norm(model.points(q) - positions, axis=2).astype(np.float32)
    return TrialFit(q, q_sd, residual, nis.astype(np.float32), flags.astype(bool), reinit)


def _coupling(model: HandModel, free: np.ndarray, settings: FilterConfig):
    """State indices (distal, proximal) and ratios of the coupled joint pairs whose joints are both free,
    and the row scale that gives their prior its standard deviation in the filter's measurement units."""
    prior = settings.dip_pip_coupling
    if prior is None:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0), 0.0
    position = {int(k): i for i, k in enumerate(free)}
    pairs = []
    for digit in prior.digits:
        distal, proximal = model.tree.index([f"{digit}_dip_flex", f"{digit}_pip_flex"])
        if int(distal) in position and int(proximal) in position:
            pairs.append((position[int(distal)], position[int(proximal)]))
    coupled = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    return coupled, np.full(len(pairs), prior.ratio), settings.marker_sd_m / np.deg2rad(prior.sd_deg)


def _initial_state(model, positions, start, free, q_full, settings):
    """State at ``start`` from a static fit of the first frame (within 20) that sees enough markers."""
    n = len(free)
    for frame in range(start, min(start + 20, len(positions))):
        if np.isfinite(positions[frame]).all(axis=1).sum() >= max(6, n // 4):
            q, _ = initial_posture(model, positions[frame], free, q_full)
            break
    else:
        q = q_full.copy()
    x = np.r_[q[free], np.zeros(n)]
    P = np.diag(np.r_[np.full(n, settings.initial_angle_sd**2), np.full(n, settings.initial_velocity_sd**2)])
    return x, P
