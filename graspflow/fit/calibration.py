"""Subject calibration (the eigenspaces paper, section 2: "a calibration phase estimates the geometric parameters
of the specific subject hand ... mainly bone lengths and position of the markers with respect to
bones"), plus the soft-tissue coefficients of the markers near joints.

One robust nonlinear least-squares problem over a set of frames chosen for what they tell (frame_selection):
unknowns are the subject's geometry, every marker's offset, the soft-tissue coefficients and each
calibration frame's posture (within the joint limits); residuals are marker misfits in units of the
marker noise (a soft-L1 loss on each marker's distance, so that an occasional outlying marker does not
bend the hand) plus weak quadratic priors that fix the gauge freedoms (a palm marker's offset trades
against the palm pose) and keep unobservable parameters at their nominal values. Each frame's misfits
depend on the shared unknowns and its own posture only, so block_lm solves each Levenberg-Marquardt
step exactly with the postures eliminated frame by frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspflow.fit.block_lm import Priors, solve_blocks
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
    length_prior, max_nfev, tolerance = settings.length_prior, settings.max_nfev, settings.tolerance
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
    seen = np.isfinite(data).all(axis=2)
    observed = np.nan_to_num(data)
    q_all = start.copy()
    lower_q, upper_q = model.tree.bounds()
    length_scale = model.geometry.prior_sd(length_prior)
    # Along the bone a marker's place is known to a few mm; its height above the bone (marker base
    # plus skin) and its lateral place much better. Tight height priors also pin each joint's zero:
    # a segment carrying one marker could otherwise trade a constant angle for a rotated offset.
    offset_sd = np.tile(np.asarray(offset_prior_m, dtype=float), n_points)
    n_global = n_geo + 3 * n_points + n_sta
    sta_rows = np.flatnonzero(sta_points)
    held_weight = np.zeros((n_frames, n_free))
    held_weight[np.ix_(is_reference, held)] = 1.0 / reference_sd
    priors = Priors(
        mean=np.r_[geometry0, model.offsets.ravel(), np.zeros(n_sta)],
        sd=np.r_[length_scale, offset_sd, np.full(n_sta, sta_prior_m)],
        block_mean=np.zeros((n_frames, n_free)),
        block_weight=held_weight,
    )

    def unpack(shared, blocks):
        geometry = HandGeometry.from_vector(shared[:n_geo])
        offsets = shared[n_geo : n_geo + 3 * n_points].reshape(n_points, 3)
        sta = np.zeros((n_points, 4))
        sta[np.ix_(sta_points, [1, 3])] = shared[n_geo + 3 * n_points :].reshape(-1, 2)
        q = q_all.copy()
        q[:, free] = blocks
        return geometry, offsets, sta, q

    def misfit(shared, blocks):
        """Marker misfits (n_frames, n_points, 3) in units of the marker noise; zero where unseen."""
        geometry, offsets, sta, q = unpack(shared, blocks)
        parent, kind, axis, fixed, seg, _, sta_joint, _, _ = HandModel(geometry, model.layout, offsets, sta).arrays()
        points = kin.points_batch(q, parent, kind, axis, fixed, seg, offsets, sta_joint, sta)
        return np.where(seen[..., None], points - observed, 0.0) / marker_sd

    def evaluate(shared, blocks, jacobian):
        """Misfits, and their derivatives: analytic in the postures, marker offsets and skin terms,
        forward differences in the geometry (the fixed transforms depend on it in many small ways)."""
        base = misfit(shared, blocks)
        if not jacobian:
            return base
        geometry, offsets, sta, q = unpack(shared, blocks)
        parent, kind, axis, fixed, seg, _, sta_joint, _, ancestors = HandModel(
            geometry, model.layout, offsets, sta
        ).arrays()
        scale = seen[:, :, None, None] / marker_sd
        jac_block = np.empty((n_frames, n_points, 3, n_free))
        for f in range(n_frames):
            _, jac = kin.points_and_jacobian(q[f], parent, kind, axis, fixed, seg, offsets, sta_joint, sta, ancestors)
            jac_block[f] = jac[:, free].reshape(n_points, 3, n_free)
        jac_block *= scale
        jac_shared = np.zeros((n_frames, n_points, 3, n_global))
        # d(point)/d(its offset) = R_segment; d/d(skin) = R_segment (t^2, 0, 0) and R_segment (0, 0, t^2).
        rotations = kin.point_frames_batch(q, parent, kind, axis, fixed, seg) * scale  # (F, P, 3, 3)
        for p in range(n_points):
            jac_shared[:, p, :, n_geo + 3 * p : n_geo + 3 * p + 3] = rotations[:, p]
        for k, p in enumerate(sta_rows):
            theta2 = q[:, sta_joint[p], None] ** 2
            jac_shared[:, p, :, n_geo + 3 * n_points + 2 * k] = rotations[:, p, :, 0] * theta2
            jac_shared[:, p, :, n_geo + 3 * n_points + 2 * k + 1] = rotations[:, p, :, 2] * theta2
        # Each geometry entry moves the fixed transforms or axes of a few joints, hence only the markers
        # below them: those are recomputed from the unshifted frames of the joints above, the other
        # markers' differences being exactly zero.
        step = 1e-6
        rot_base, pos_base = kin.joint_frames_batch(q, parent, kind, axis, fixed)
        for g in range(n_geo):
            shifted = shared[:n_geo].copy()
            shifted[g] += step
            _, _, axis_g, fixed_g, *_ = HandModel(
                HandGeometry.from_vector(shifted), model.layout, offsets, sta
            ).arrays()
            changed = (axis_g != axis).any(axis=1) | (fixed_g != fixed).any(axis=(1, 2))
            wanted = np.flatnonzero((ancestors & changed).any(axis=1))
            if not len(wanted):
                continue
            points = kin.points_batch_changed(
                q, parent, kind, axis_g, fixed_g, seg, offsets, sta_joint, sta, rot_base, pos_base, changed, wanted
            )
            shifted_misfit = np.where(seen[:, wanted, None], points - observed[:, wanted], 0.0) / marker_sd
            jac_shared[..., g][:, wanted] = (shifted_misfit - base[:, wanted]) / step
        return base, jac_shared, jac_block

    lower, upper = lower_q[free], upper_q[free]

    def solve(shared, blocks):
        # The loss turns from quadratic to linear around a marker misfit of 3 noise sd.
        solution = solve_blocks(
            evaluate, shared, blocks, priors, lower, upper, loss_scale=3.0, max_evaluations=max_nfev, ftol=tolerance
        )
        return solution.shared, solution.blocks

    shared, blocks = solve(priors.mean.copy(), start[:, free])
    # Second pass: a frame whose start posture sent it into a wrong basin (a thumb folded the other
    # way) keeps a large misfit that the robust loss merely tolerates. Restart those frames from a
    # static fit with the calibrated model and solve again.
    geometry, offsets, sta, q = unpack(shared, blocks)
    fitted = HandModel(geometry, model.layout, offsets, sta)
    frame_rms = np.sqrt(np.nanmean(np.sum((fitted.points(q) - data) ** 2, axis=2), axis=1))
    stuck = np.flatnonzero((frame_rms > 3.0 * np.median(frame_rms)) & ~is_reference)
    if len(stuck):
        for f in stuck:
            q[f] = initial_posture(fitted, data[f], free, rest)[0]
        shared, blocks = solve(shared, q[:, free])
    geometry, offsets, sta, q = unpack(shared, blocks)
    fitted = HandModel(geometry, model.layout, offsets, sta)
    errors = np.linalg.norm(fitted.points(q) - data, axis=2)
    per_marker = np.sqrt(np.nanmean(errors**2, axis=0))
    return Calibration(subject, geometry, offsets, sta, frames, float(np.sqrt(np.nanmean(errors**2))), per_marker)
