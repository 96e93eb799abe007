"""Subject calibration (seed 000, section 2: "a calibration phase estimates the geometric parameters
of the specific subject hand ... mainly bone lengths and position of the markers with respect to
bones"), plus the soft-tissue coefficients of the markers near joints.

One robust nonlinear least-squares problem over a set of frames chosen for what they tell (frame_selection):
unknowns are the subject's geometry, every marker's offset, the soft-tissue coefficients and each
calibration frame's posture; residuals are marker misfits in units of the marker noise (soft-L1 loss,
so occasional outliers do not bend the hand) plus weak priors that fix the gauge freedoms (a palm
marker's offset trades against the palm pose) and keep unobservable parameters at their nominal values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix

from graspflow.fit.config import CalibrationSettings
from graspflow.fit.ik import initial_posture
from graspflow.hand import kinematics as kin
from graspflow.hand.model import HandGeometry, HandModel


@dataclass
class Calibration:
    """What calibration found for one subject, and how well it explains its frames."""

    subject: str
    geometry: HandGeometry
    offsets: np.ndarray  # (n_points, 3) metres
    sta: np.ndarray  # (n_points, 4) soft-tissue coefficients
    frames: np.ndarray  # indices of the calibration frames
    residual_rms_m: float
    per_marker_rms_m: np.ndarray  # (n_points,)

    def apply(self, model: HandModel) -> HandModel:
        return HandModel(self.geometry, model.layout, self.offsets.copy(), self.sta.copy(), model.tree)


def calibrate(
    model: HandModel,
    positions: np.ndarray,
    frames: np.ndarray,
    free: np.ndarray,
    rest: np.ndarray,
    *,
    settings: CalibrationSettings,
    reference: np.ndarray | None = None,
    subject: str = "",
    postures: np.ndarray | None = None,
) -> Calibration:
    """Calibrate ``model`` on ``positions[frames]`` (n_frames, n_points, 3); ``free`` joints per frame.

    ``reference`` frames show the zero posture (the flat hand of the protocol): their joint angles are
    held at zero within ``settings.reference_sd_deg``. They pin each joint's zero, which a single marker on a
    segment cannot (its offset could rotate with a constant angle error). ``postures`` are the frames'
    starting postures where the frame selection already solved them (else static IK here).
    """
    with_sta = settings.soft_tissue
    marker_sd = settings.marker_sd_mm / 1000.0
    offset_prior_m = tuple(v / 1000.0 for v in settings.offset_prior_mm)
    length_prior, max_nfev = settings.length_prior, settings.max_nfev
    sta_prior_m = settings.soft_tissue_prior_mm / 1000.0
    reference_sd = np.deg2rad(settings.reference_sd_deg)
    reference = np.array([], dtype=int) if reference is None else np.asarray(reference)
    frames = np.concatenate([frames, reference])
    data = positions[frames]
    n_frames, n_points, _ = data.shape
    geometry0 = model.geometry.to_vector()
    n_geo = len(geometry0)
    sta_points = np.array([j is not None for j in model.layout.sta_joints]) if with_sta else np.zeros(n_points, bool)
    # Skin sliding is estimated as quadratic in the joint angle (along and above the bone). Linear
    # terms are left out: a displacement proportional to the angle trades against the angle itself
    # (a scale error) and biased interphalangeal angles by about 4 deg on noiseless lab data.
    n_sta = int(sta_points.sum()) * 2
    n_free = len(free)
    # Starting postures: static IK per frame with the nominal model.
    solved = 0 if postures is None else len(postures)
    start = np.array(
        [postures[k] if k < solved else initial_posture(model, data[k], free, rest)[0] for k in range(n_frames)]
    )
    is_reference = np.r_[np.zeros(n_frames - len(reference), bool), np.ones(len(reference), bool)]
    held = np.array([i for i, j in enumerate(free) if j >= 6])  # positions in `free` of the hand's joints
    start[np.ix_(is_reference, free[held])] = 0.0
    x0 = np.concatenate([geometry0, model.offsets.ravel(), np.zeros(n_sta), start[:, free].ravel()])
    seen = np.isfinite(data).all(axis=2)
    observed = np.nan_to_num(data)
    q_all = start.copy()
    lower_q, upper_q = model.tree.bounds()
    length_scale = model.geometry.prior_sd(length_prior)

    def unpack(x):
        geometry = HandGeometry.from_vector(x[:n_geo])
        offsets = x[n_geo : n_geo + 3 * n_points].reshape(n_points, 3)
        sta = np.zeros((n_points, 4))
        sta[np.ix_(sta_points, [1, 3])] = x[n_geo + 3 * n_points : n_geo + 3 * n_points + n_sta].reshape(-1, 2)
        q = q_all.copy()
        q[:, free] = x[n_geo + 3 * n_points + n_sta :].reshape(n_frames, n_free)
        return geometry, offsets, sta, q

    def residuals(x):
        geometry, offsets, sta, q = unpack(x)
        trial = HandModel(geometry, model.layout, offsets, sta)
        parent, kind, axis, fixed, seg, _, sta_joint, _, _ = trial.arrays()
        points = kin.points_batch(q, parent, kind, axis, fixed, seg, offsets, sta_joint, sta)
        misfit = np.where(seen[..., None], points - observed, 0.0) / marker_sd
        return np.concatenate(
            [
                misfit.ravel(),
                (x[:n_geo] - geometry0) / length_scale,
                (x[n_geo : n_geo + 3 * n_points] - model.offsets.ravel()) / offset_sd,
                x[n_geo + 3 * n_points : n_geo + 3 * n_points + n_sta] / sta_prior_m,
                (q[np.ix_(is_reference, free[held])] / reference_sd).ravel(),
            ]
        )

    # Along the bone a marker's place is known to a few mm; its height above the bone (marker base
    # plus skin) and its lateral place much better. Tight height priors also pin each joint's zero:
    # a segment carrying one marker could otherwise trade a constant angle for a rotated offset.
    offset_sd = np.tile(np.asarray(offset_prior_m, dtype=float), n_points)
    n_global = n_geo + 3 * n_points + n_sta
    sta_rows = np.flatnonzero(sta_points)
    held_cols = np.array([n_global + f * n_free + h for f in np.flatnonzero(is_reference) for h in held], dtype=int)

    def jacobian(x):
        """Analytic in the postures, marker offsets and skin terms; finite differences in the geometry."""
        geometry, offsets, sta, q = unpack(x)
        trial = HandModel(geometry, model.layout, offsets, sta)
        parent, kind, axis, fixed, seg, _, sta_joint, _, ancestors = trial.arrays()
        mask = np.repeat(seen, 3, axis=1).reshape(n_frames, n_points * 3)
        blocks_r, blocks_c, blocks_v = [], [], []
        # d(points)/d(posture): one dense (3 n_points x n_free) block per frame.
        for f in range(n_frames):
            _, jac = kin.points_and_jacobian(q[f], parent, kind, axis, fixed, seg, offsets, sta_joint, sta, ancestors)
            block = jac[:, free] * mask[f][:, None] / marker_sd
            r, c = np.nonzero(block)
            blocks_r.append(f * 3 * n_points + r)
            blocks_c.append(n_global + f * n_free + c)
            blocks_v.append(block[r, c])
        # d(points)/d(offset) = R_segment; d/d(skin) = R_segment (t^2, 0, 0) and R_segment (0, 0, t^2).
        rotations = kin.point_frames_batch(q, parent, kind, axis, fixed, seg)  # (F, P, 3, 3)
        f_idx, p_idx, a_idx, b_idx = np.meshgrid(
            np.arange(n_frames), np.arange(n_points), np.arange(3), np.arange(3), indexing="ij"
        )
        values = rotations * seen[:, :, None, None] / marker_sd
        blocks_r.append(((f_idx * n_points + p_idx) * 3 + a_idx).ravel())
        blocks_c.append((n_geo + 3 * p_idx + b_idx).ravel())
        blocks_v.append(values.ravel())
        for k, p in enumerate(sta_rows):
            theta2 = q[:, sta_joint[p]] ** 2 * seen[:, p] / marker_sd
            for slot, b in ((0, 0), (1, 2)):
                rows = (np.arange(n_frames)[:, None] * n_points + p) * 3 + np.arange(3)[None, :]
                blocks_r.append(rows.ravel())
                blocks_c.append(np.full(rows.size, n_geo + 3 * n_points + 2 * k + slot))
                blocks_v.append((rotations[:, p, :, b] * theta2[:, None]).ravel())
        # Geometry by forward differences (the fixed transforms depend on it in many small ways).
        base = residuals(x)[: n_frames * n_points * 3]
        for g in range(n_geo):
            step = 1e-6
            shifted = x.copy()
            shifted[g] += step
            column = (residuals(shifted)[: n_frames * n_points * 3] - base) / step
            r = np.flatnonzero(column)
            blocks_r.append(r)
            blocks_c.append(np.full(r.size, g))
            blocks_v.append(column[r])
        # Priors: diagonal.
        prior_rows = n_frames * n_points * 3 + np.arange(n_global)
        blocks_r.append(prior_rows)
        blocks_c.append(np.arange(n_global))
        blocks_v.append(1.0 / np.r_[length_scale, offset_sd, np.full(n_sta, sta_prior_m)])
        blocks_r.append(n_frames * n_points * 3 + n_global + np.arange(len(held_cols)))
        blocks_c.append(held_cols)
        blocks_v.append(np.full(len(held_cols), 1.0 / reference_sd))
        rows = np.concatenate(blocks_r)
        cols = np.concatenate(blocks_c)
        vals = np.concatenate(blocks_v)
        shape = (n_frames * n_points * 3 + n_global + len(held_cols), n_global + n_frames * n_free)
        return coo_matrix((vals, (rows, cols)), shape=shape).tocsr()

    lower = np.r_[np.full(n_global, -np.inf), np.tile(lower_q[free], n_frames)]
    upper = np.r_[np.full(n_global, np.inf), np.tile(upper_q[free], n_frames)]
    x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)

    def solve(x_start):
        return least_squares(
            residuals,
            x_start,
            jac=jacobian,
            bounds=(lower, upper),
            loss="soft_l1",
            f_scale=3.0,
            method="trf",
            tr_solver="lsmr",
            max_nfev=max_nfev,
            x_scale="jac",
        ).x

    x = solve(x0)
    # Second pass: a frame whose start posture sent it into a wrong basin (a thumb folded the other
    # way) keeps a large misfit that the robust loss merely tolerates. Restart those frames from a
    # static fit with the calibrated model and solve again.
    geometry, offsets, sta, q = unpack(x)
    fitted = HandModel(geometry, model.layout, offsets, sta)
    frame_rms = np.sqrt(np.nanmean(np.sum((fitted.points(q) - data) ** 2, axis=2), axis=1))
    stuck = np.flatnonzero((frame_rms > 3.0 * np.median(frame_rms)) & ~is_reference)
    if len(stuck):
        for f in stuck:
            q[f] = initial_posture(fitted, data[f], free, rest)[0]
        x = np.clip(np.r_[x[:n_global], q[:, free].ravel()], lower + 1e-9, upper - 1e-9)
        x = solve(x)
    geometry, offsets, sta, q = unpack(x)
    fitted = HandModel(geometry, model.layout, offsets, sta)
    errors = np.linalg.norm(fitted.points(q) - data, axis=2)
    per_marker = np.sqrt(np.nanmean(errors**2, axis=0))
    return Calibration(subject, geometry, offsets, sta, frames, float(np.sqrt(np.nanmean(errors**2))), per_marker)
