"""Static fits: the palm pose from rigid markers (Kabsch) and least-squares inverse kinematics."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from graspflow.hand.model import HandModel


def kabsch(model_points: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising |R a + t - b| over corresponding rows (Kabsch 1976)."""
    a0, b0 = model_points.mean(axis=0), observed.mean(axis=0)
    u, _, vt = np.linalg.svd((model_points - a0).T @ (observed - b0))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return rotation, b0 - rotation @ a0


def euler_zyx(rotation: np.ndarray) -> np.ndarray:
    """Angles (rz, ry, rx) with R = Rz Ry Rx, the order of the model's root joints."""
    ry = np.arcsin(-np.clip(rotation[2, 0], -1.0, 1.0))
    rz = np.arctan2(rotation[1, 0], rotation[0, 0])
    rx = np.arctan2(rotation[2, 1], rotation[2, 2])
    return np.array([rz, ry, rx])


def root_pose_from_markers(model: HandModel, q_tree: np.ndarray, observed: np.ndarray) -> np.ndarray | None:
    """Root coordinates (tx, ty, tz, rz, ry, rx) aligning the rigid root markers; None if < 3 are seen."""
    rigid = np.array(model.layout.rigid_root) & np.isfinite(observed).all(axis=1)
    if rigid.sum() < 3:
        return None
    q0 = q_tree.copy()
    q0[:6] = 0.0
    at_origin = model.points(q0)[0]
    rotation, translation = kabsch(at_origin[rigid], observed[rigid])
    return np.r_[translation, euler_zyx(rotation)]


def solve_posture(
    model: HandModel,
    observed: np.ndarray,
    q_start: np.ndarray,
    free: np.ndarray,
    *,
    prior: np.ndarray | None = None,
    prior_sd: float = 1.0,
    arrays=None,
    loss: str = "soft_l1",
    marker_sd: float = 0.002,
    f_scale: float = 2.0,
) -> tuple[np.ndarray, float]:
    """Least-squares IK of one frame: free joints (tree indices) that bring the points onto ``observed``.

    Residuals are in units of ``marker_sd`` (robust ``loss`` beyond ``f_scale`` of them). Missing
    points (NaN) are skipped; angles stay inside the joint limits; a weak prior (``prior_sd`` rad,
    towards ``prior`` or the start) keeps unobserved joints where they were. Returns the posture (tree
    order) and the RMS residual of the seen points in metres.
    """
    arrays = arrays or model.arrays()
    seen = np.isfinite(observed).all(axis=1)
    rows = np.repeat(seen, 3)
    lower, upper = model.tree.bounds()
    q = q_start.copy()
    prior = q_start[free] if prior is None else prior[free]
    weight = np.where(np.isin(free, np.arange(len(model.tree.root_joints))), 0.0, 1.0 / prior_sd)

    def residual(x):
        q[free] = x
        points, _ = model.points_and_jacobian(q, arrays)
        return np.r_[(points[seen] - observed[seen]).ravel() / marker_sd, weight * (x - prior)]

    def jacobian(x):
        q[free] = x
        _, jac = model.points_and_jacobian(q, arrays)
        return np.r_[jac[rows][:, free] / marker_sd, np.diag(weight)]

    start = np.clip(q_start[free], lower[free] + 1e-9, upper[free] - 1e-9)
    result = least_squares(
        residual,
        start,
        jac=jacobian,
        bounds=(lower[free], upper[free]),
        loss=loss,
        f_scale=f_scale,
        x_scale="jac",
        max_nfev=200,
    )
    q[free] = result.x
    points, _ = model.points_and_jacobian(q, arrays)
    rms = float(np.sqrt(np.mean(np.sum((points[seen] - observed[seen]) ** 2, axis=1)))) if seen.any() else np.nan
    return q, rms


def initial_posture(
    model: HandModel, observed: np.ndarray, free: np.ndarray, rest: np.ndarray
) -> tuple[np.ndarray, float]:
    """Kabsch for the palm pose, then IK of everything from a rest posture."""
    q = rest.copy()
    root = root_pose_from_markers(model, q, observed)
    if root is not None:
        q[:6] = root
        # Pose only first (fingers at rest), then everything.
        q, _ = solve_posture(model, observed, q, np.array([i for i in free if i < 8]))
    return solve_posture(model, observed, q, free)
