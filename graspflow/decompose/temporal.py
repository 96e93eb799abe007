"""Temporal synergies of kinaesthetic demonstrations (the kinaesthetic paper, section II-B).

Per demonstration: drop the stationary samples before the first and after the last fingertip contact,
smooth each joint with a 3rd-order Savitzky-Golay filter of frame 9, and decompose the N x M joint
matrix J = U S V^T (Eq. 1): U eigenpostures, S their significance, V the temporal modulation vectors.
RMSE_i^(k) (Eq. 2) measures each joint's reconstruction with k primitives. To merge demonstrations,
the SVD of their concatenated matrices gives common eigenpostures; each demonstration's modulation
samples (time, v_i) are clustered with K-Means (K from the longest demonstration, 7 by default) and
cubic splines through the centroids (the milestones) give one modulation curve per primitive; the
preshaping policy is then J(t) = U_k S_k v_k(t)^T.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import savgol_filter
from sklearn.cluster import KMeans


def active_samples(contact: np.ndarray) -> slice:
    """From the first to the last sample with any fingertip contact (all when none is recorded)."""
    touching = np.flatnonzero(np.asarray(contact, dtype=bool))
    if len(touching) == 0:
        return slice(0, len(contact))
    return slice(int(touching[0]), int(touching[-1]) + 1)


def preprocess(joints: np.ndarray, contact: np.ndarray | None, order: int = 3, frame: int = 9) -> np.ndarray:
    """Stationary samples removed, then Savitzky-Golay (order 3, frame 9): the N x M matrix J."""
    joints = np.asarray(joints, dtype=float)
    if contact is not None:
        joints = joints[active_samples(contact)]
    if len(joints) >= frame:
        joints = savgol_filter(joints, frame, order, axis=0)
    return joints.T  # N joints x M samples, as the paper writes J


def rmse_by_primitives(J: np.ndarray) -> np.ndarray:
    """RMSE_i^(k) of Eq. 2 per joint (rows k = 1..N, columns joints): sqrt(sum_t (U_k S_k V_k^T - J)^2 / M)."""
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    n, m = J.shape
    out = np.zeros((n, n))  # k beyond the rank (fewer samples than joints) reconstructs exactly
    for k in range(1, len(S) + 1):
        approx = (U[:, :k] * S[:k]) @ Vt[:k]
        out[k - 1] = np.sqrt(np.sum((approx - J) ** 2, axis=1) / m)
    return out


def milestone_splines(milestones_t: np.ndarray, milestones_v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """v(t) (len(t), k): one cubic spline per primitive through its (K, k) milestones."""
    t = np.asarray(t, dtype=float)
    columns = []
    for i in range(milestones_v.shape[1]):
        knots = milestones_t[:, i]
        # Before the first and after the last milestone the policy holds (no extrapolation).
        columns.append(CubicSpline(knots, milestones_v[:, i])(np.clip(t, knots[0], knots[-1])))
    return np.column_stack(columns)


@dataclass(frozen=True)
class PreshapePolicy:
    """Joint trajectories from k primitives: J(t) = U_k S_k v(t)^T, with v(t) the milestone splines."""

    eigenpostures: np.ndarray  # (N, k) columns of U
    significance: np.ndarray  # (k,)
    milestones_t: np.ndarray  # (K, k) normalised time in [0, 1] of each primitive's milestones, increasing
    milestones_v: np.ndarray  # (K, k) modulation values at the milestones
    joint_names: tuple[str, ...]

    def modulation(self, t: np.ndarray) -> np.ndarray:
        """v(t) (len(t), k): one cubic spline per primitive through its milestones."""
        return milestone_splines(self.milestones_t, self.milestones_v, t)

    def trajectory(self, t: np.ndarray) -> np.ndarray:
        """Joint values (len(t), N) at normalised times t."""
        return (self.modulation(t) * self.significance) @ self.eigenpostures.T


def merge_demonstrations(
    matrices: list[np.ndarray], k: int, joint_names: tuple[str, ...], clusters: int | None = 7, seed: int = 0
) -> tuple[PreshapePolicy, np.ndarray, np.ndarray]:
    """SVD of the concatenated demonstrations, K-Means milestones of the modulation vectors, cubic splines.

    Each sample of each demonstration becomes a point (normalised time, v_i) for each common primitive i;
    K-Means finds ``clusters`` centroids of these points per primitive (default 7, the kinaesthetic paper's choice from
    its longest demonstration; ``None`` takes the longest demonstration's length / 20).
    Returns the policy, the modulation samples and their demonstration index (for the figure).
    """
    J = np.hstack(matrices)
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    k = min(k, len(S))
    times, values, owner, start = [], [], [], 0
    for d, M in enumerate(matrices):
        width = M.shape[1]
        times.append(np.linspace(0.0, 1.0, width))
        values.append(Vt[:k, start : start + width].T)
        owner.append(np.full(width, d))
        start += width
    t, v, owner = np.concatenate(times), np.vstack(values), np.concatenate(owner)
    if clusters is None:
        clusters = max(4, max(M.shape[1] for M in matrices) // 20)
    # Each primitive's samples (t, v_i) are clustered on their own (the kinaesthetic paper's Fig. 5). Time is weighted
    # so
    # that the clusters are stretches of the movement: a centroid then averages the demonstrations over
    # one stretch, instead of following one demonstration's level and then another's.
    mt, mv = np.empty((clusters, k)), np.empty((clusters, k))
    for i in range(k):
        weight = 30.0 * (float(np.std(v[:, i])) or 1.0) / float(np.std(t))
        model = KMeans(n_clusters=clusters, n_init=10, random_state=seed).fit(np.column_stack([t * weight, v[:, i]]))
        centres = model.cluster_centers_[np.argsort(model.cluster_centers_[:, 0])]
        mt[:, i], mv[:, i] = centres[:, 0] / weight, centres[:, 1]
        for j in range(1, len(mt)):  # the spline needs strictly increasing knots
            mt[j, i] = max(mt[j, i], mt[j - 1, i] + 1e-9)
    policy = PreshapePolicy(U[:, :k], S[:k], mt, mv, joint_names)
    return policy, np.column_stack([t, v]), owner
