"""Postural synergies of joint-angle postures: PCA and ICA (the contactpose paper), NMF, NMF-SC and k-means prototypes.

Each function takes postures X (n_postures, n_joints) in radians and returns a :class:`Synergies`:
components in joint space, per-posture scores, and what the method says about its components.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import kurtosis
from sklearn.cluster import KMeans
from sklearn.decomposition import NMF, PCA, FastICA
from sklearn.exceptions import ConvergenceWarning

from graspflow.decompose.nmfsc import SparseNMF


@dataclass
class Synergies:
    method: str
    mean: np.ndarray  # (n_joints,) posture the components are added to
    components: np.ndarray  # (k, n_joints)
    scores: np.ndarray  # (n_postures, k)
    coefficient_range: np.ndarray  # (k, 2) coefficients that keep reconstructions meaningful
    extra: dict = field(default_factory=dict)  # per-component facts (variance, kurtosis, sparseness, ...)
    converged: bool = True  # an iterative method reached its tolerance

    def reconstruct(self, k: int | None = None) -> np.ndarray:
        k = len(self.components) if k is None else k
        return self.mean + self.scores[:, :k] @ self.components[:k]


def pca_synergies(X: np.ndarray, k: int) -> Synergies:
    """PCA as the contactpose paper's section III-C: components, variance explained, and each PC's coefficient
    range.

    The contactpose paper: "the range of the coefficients is determined by the covariance between the original data
    and the unit-scaled components" -- the covariance of the data with a unit-length PC is the PC's
    standard deviation, so coefficients span +-2 sd (95 % of the postures along it).
    """
    # At most the rank of the centred postures: a direction of no variance is no synergy, and its orientation
    # in the null space is whatever the SVD's rounding leaves (it differs between BLAS kernels).
    model = PCA(n_components=min(k, len(X) - 1, X.shape[1])).fit(X)
    kept = model.explained_variance_ > 1e-12 * model.explained_variance_.sum()
    if not kept.all():
        model.components_, model.n_components_ = model.components_[kept], int(kept.sum())
        model.explained_variance_ = model.explained_variance_[kept]
        model.explained_variance_ratio_ = model.explained_variance_ratio_[kept]
        model.singular_values_ = model.singular_values_[kept]
    scores = model.transform(X)
    sd = np.sqrt(model.explained_variance_)
    return Synergies(
        "pca",
        model.mean_,
        model.components_,
        scores,
        np.stack([-2 * sd, 2 * sd], axis=1),
        {
            "explained_variance": model.explained_variance_,
            "explained_variance_ratio": model.explained_variance_ratio_,
            "cumulative_variance_ratio": np.cumsum(model.explained_variance_ratio_),
        },
    )


def ica_synergies(X: np.ndarray, k: int, lower: np.ndarray, upper: np.ndarray, seed: int = 0) -> Synergies:
    """FastICA (the contactpose paper's section III-D) with what that paper left to future work:

    - components ranked by the excess kurtosis of their sources (heavy tails first), not by hand;
    - each component's sign fixed so that its source is positively skewed, and its coefficient range the
      largest [c_min, c_max] for which mean + c * component stays inside the joint limits (its Table I)
      and within the sources' observed range.
    """
    # Converged far past scikit-learn's default tolerance (1e-4): FastICA's fixed-point iteration amplifies
    # rounding early on, and stopped at 1e-4 the components of two BLAS kernels differ by 1e-8; at 1e-10, by
    # 1e-11 (measured on the lab glove). Where it does not converge, the postures do not identify
    # independent components and the ones returned follow rounding; ``converged`` says so.
    model = FastICA(
        n_components=min(k, len(X) - 1, X.shape[1]), whiten="unit-variance", random_state=seed, max_iter=5000, tol=1e-10
    )
    sources, converged = _fit_transform(model, X)
    mixing = model.mixing_.T  # (k, n_joints): posture = mean + sources @ mixing
    skew = np.mean(sources**3, axis=0)
    sign = np.where(skew < 0, -1.0, 1.0)
    sources, mixing = sources * sign, mixing * sign[:, None]
    tails = kurtosis(sources, axis=0)
    order = np.argsort(-tails)
    sources, mixing, tails = sources[:, order], mixing[order], tails[order]
    mean = model.mean_
    ranges = np.stack([_limit_range(mean, c, lower, upper, sources[:, j]) for j, c in enumerate(mixing)])
    return Synergies("ica", mean, mixing, sources, ranges, {"kurtosis": tails}, converged=converged)


def _fit_transform(model, X: np.ndarray) -> tuple[np.ndarray, bool]:
    """The model's fit_transform, and whether it converged: its ConvergenceWarning goes to the stage's
    summary rather than to the terminal."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        encodings = model.fit_transform(X)
    return encodings, not any(issubclass(w.category, ConvergenceWarning) for w in caught)


def _limit_range(mean, component, lower, upper, observed) -> np.ndarray:
    """Largest interval of c (containing 0, within the observed sources) keeping mean + c * component in limits."""
    low, high = float(observed.min()), float(observed.max())
    with np.errstate(divide="ignore", invalid="ignore"):
        to_upper = (upper - mean) / component
        to_lower = (lower - mean) / component
    for bound in np.r_[to_upper, to_lower]:
        if not np.isfinite(bound):
            continue
        if bound > 0:
            high = min(high, bound)
        elif bound < 0:
            low = max(low, bound)
    return np.array([min(low, 0.0), max(high, 0.0)])


def nonnegative_shift(X: np.ndarray, lower: np.ndarray) -> np.ndarray:
    """Angles made non-negative for NMF by measuring each from its joint's lower anatomical limit (the contactpose
    paper's Table I); a posture fitted slightly outside a limit is clipped at zero."""
    return np.maximum(X - lower, 0.0)


def nmf_synergies(X: np.ndarray, k: int, lower: np.ndarray, seed: int = 0, sparse: float | None = None) -> Synergies:
    """NMF (scikit-learn) or NMF-SC (Hoyer, sparse components) on angles shifted by the lower limits."""
    V = nonnegative_shift(X, lower)
    if sparse is None:
        model = NMF(n_components=min(k, *V.shape), init="nndsvda", max_iter=2000, random_state=seed)
        method = "nmf"
    else:
        model = SparseNMF(
            min(k, *V.shape), sparseness_components=sparse, sparseness_encodings=None, max_iter=500, random_state=seed
        )
        method = "nmfsc"
    H, converged = _fit_transform(model, V)
    W = model.components_
    from graspflow.decompose.nmfsc import sparseness

    span = np.stack([np.zeros(len(W)), np.quantile(H, 0.95, axis=0)], axis=1)
    return Synergies(method, lower.copy(), W, H, span, {"sparseness": sparseness(W, axis=1)}, converged=converged)


def kmeans_prototypes(X: np.ndarray, k: int, seed: int = 0) -> Synergies:
    """k-means prototypes as a decomposition (the multimodal paper): each posture encoded one-hot by its nearest
    centroid."""
    model = KMeans(n_clusters=min(k, len(X)), n_init=10, random_state=seed).fit(X)
    scores = np.eye(model.n_clusters)[model.labels_]
    return Synergies(
        "kmeans",
        np.zeros(X.shape[1]),
        model.cluster_centers_,
        scores,
        np.tile([0.0, 1.0], (model.n_clusters, 1)),
        {"size": np.bincount(model.labels_, minlength=model.n_clusters)},
    )


def principal_angles_deg(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Principal angles (degrees) between the row spaces of A (k, n) and B (m, n)."""
    qa, _ = np.linalg.qr(A.T)
    qb, _ = np.linalg.qr(B.T)
    cosines = np.clip(np.linalg.svd(qa.T @ qb, compute_uv=False), -1.0, 1.0)
    return np.rad2deg(np.arccos(cosines))
