"""One eigenspace (the eigenspaces paper, section 3): a mean posture plus orthonormal directions, its errors and
thresholds.

delta (Eq. 1) is a posture's reconstruction error in an eigenspace and rho (Eq. 2) the RMS error of its
members; every threshold is a multiple of ``sigma`` (Tables 2 and 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

# Values closer than this, relative to delta_th (errors) or to their own scale (savings), are one value:
# which of two equally near postures enters an eigenspace, which of two identical eigenspaces is kept, or
# whether a saving of zero is a gain, must not hang on the last bits of the arithmetic (the BLAS kernel,
# the CPU, a rounding of the input). Ties are then broken by index.
TIE_TOLERANCE = 1e-8

# Eigenspaces whose errors are computed together in one matrix product (bounds the memory used).
_SCAN_CHUNK_COLUMNS = 256


@dataclass
class Eigenspace:
    """One eigenspace while the algorithm runs: its members define mean, basis and error."""

    members: np.ndarray  # sorted int indices into the data
    dimension: int
    mean: np.ndarray | None = None  # (n_features,)
    basis: np.ndarray | None = None  # (dimension, n_features), orthonormal rows
    rho: float = 0.0  # RMS reconstruction error of the members (Eq. 2)
    growing: bool = True
    held: np.ndarray | None = None  # every posture it has ever held (for the stopping rule)
    total: np.ndarray | None = None  # sum of the members
    scatter: np.ndarray | None = None  # sum of the members' outer products

    @property
    def size(self) -> int:
        return len(self.members)


@dataclass(frozen=True)
class Thresholds:
    """Table 2 and 3 of the eigenspaces paper, in the data's units (sigma already applied)."""

    sigma: float
    delta: float  # delta_th: a datapoint may enter below this error
    rho_upgrade: float  # rho_th2: below it the eigenspace is good as it is
    rho_accept: float  # rho_th1: a dimension upgrade is accepted below it
    k3: float  # K3/K0
    k2: float  # K2/K0, cost of one coefficient
    k1: float = 1.0  # K1/K0, cost of one eigendirection (= one posture, the eigenspaces paper after Eq. 4)
    max_dimension: int = 2**31  # no dimension upgrade beyond it

    @property
    def tie(self) -> float:
        """Errors (delta) closer than this are tied."""
        return TIE_TOLERANCE * self.delta

    @property
    def squared_tie(self) -> float:
        """Squared errors under delta_th closer than this are tied (|a^2 - b^2| <= 2 delta_th |a - b|)."""
        return 2.0 * self.delta * self.tie


SIGMA_NORMS = ("median_variance", "mean_variance", "spectral", "frobenius")


def covariance_sigma(X: np.ndarray, scale: float = 0.75, norm: str = "mean_variance") -> float:
    """sigma = scale * sqrt(||Cov(X)||) (Table 3 of the eigenspaces paper), for a choice of matrix norm.

    ``median_variance`` (the estimator's default): the median of the joints' variances, the variance per
    element of a posture as ``mean_variance`` has it but robust to the few joints that carry most of the
    data's spread. Those are the joints along which grasp types differ most (on the real iCub Grasp
    Dataset, two of nine encoders hold 92 % of the variance, and the mean sets sigma 3.9 times the median),
    and a sigma that includes their spread lets one eigenspace hold several types within delta_th.
    ``mean_variance``: trace / n_features, the same per-element view that sets K2/K0 = 1/24.
    ``spectral`` (the largest eigenvalue) and ``frobenius`` make sigma about the spread of the whole data
    set along its first principal component: on the lab's postures that is 49 deg, and every grasp type
    then falls into a handful of eigenspaces.
    """
    cov = np.atleast_2d(np.cov(X, rowvar=False))
    if norm == "median_variance":
        value = float(np.median(np.diag(cov)))
    elif norm == "mean_variance":
        value = np.trace(cov) / cov.shape[0]
    elif norm == "spectral":
        value = np.linalg.eigvalsh(cov)[-1]
    elif norm == "frobenius":
        value = np.linalg.norm(cov)
    else:
        raise ValueError(f"sigma_norm must be one of {SIGMA_NORMS}, got {norm!r}")
    return scale * float(np.sqrt(value))


def _covariance(count: int, total: np.ndarray, scatter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and (biased) covariance of a set from its sums: ``total`` = sum of the points, ``scatter`` = sum
    of their outer products. Growing an eigenspace then only adds the new points' sums (no SVD of all
    members per step)."""
    mean = total / count
    return mean, scatter / count - np.outer(mean, mean)


@njit(cache=True)
def rho_by_dimension(ascending_values):
    """rho(d) (Eq. 2) for d = 0 .. D from the eigenvalues of the members' covariance (ascending, as eigh
    gives them): the root of the variance left after the d largest."""
    left = np.cumsum(np.maximum(ascending_values, 0.0))[::-1]
    return np.sqrt(np.append(left, 0.0))


def refit(space: Eigenspace, X: np.ndarray, limits: Thresholds | None = None) -> Eigenspace:
    """Recompute sums, mean, basis and rho from the members at the space's dimension, or with ``limits`` at
    the lowest dimension up to it whose error is still under rho_th2 (3.3.1); one eigendecomposition."""
    points = X[space.members]
    space.total, space.scatter = points.sum(axis=0), points.T @ points
    d = min(space.dimension, max(space.size - 1, 0), X.shape[1])
    space.mean, cov = _covariance(space.size, space.total, space.scatter)
    if d:
        values, vectors = np.linalg.eigh(cov)
        rho = rho_by_dimension(values)
        while limits is not None and d > 0 and rho[d - 1] < limits.rho_upgrade:
            d -= 1
        space.basis, space.rho = signed_directions(vectors[:, ::-1][:, :d].T), float(rho[d])
    if d == 0:  # an order-0 space is its mean; rho(0) needs only the trace
        space.basis, space.rho = np.empty((0, X.shape[1])), float(np.sqrt(max(np.trace(cov), 0.0)))
    space.dimension = d
    return space


def refit_all(spaces: list[Eigenspace], X: np.ndarray) -> None:
    """:func:`refit` each of ``spaces``; eigenspaces with the same members and dimension (many seeds grow
    into the same eigenspace) share one refit, the very arrays, so that they are the same numbers and tie
    exactly."""
    fitted: dict[tuple, list[Eigenspace]] = {}
    for space in spaces:
        m = space.members
        key = (space.dimension, len(m), int(m[0]) if len(m) else -1, int(m[-1]) if len(m) else -1, int(m.sum()))
        twin = next((t for t in fitted.get(key, ()) if np.array_equal(t.members, m)), None)
        if twin is None:
            fitted.setdefault(key, []).append(refit(space, X))
            continue
        if space.held is not None and np.array_equal(space.held, m):
            space.held = twin.members
        space.members, space.dimension, space.rho = twin.members, twin.dimension, twin.rho
        space.mean, space.basis, space.total, space.scatter = twin.mean, twin.basis, twin.total, twin.scatter


def signed_directions(directions: np.ndarray) -> np.ndarray:
    """Eigenvectors with a sign that does not depend on the LAPACK build: each row's largest component
    (the first of those within 1e-6 of it) is positive."""
    magnitude = np.abs(directions)
    lead = np.argmax(magnitude >= magnitude.max(axis=1, keepdims=True) * (1 - 1e-6), axis=1)
    signs = np.where(directions[np.arange(len(directions)), lead] < 0, -1.0, 1.0)
    return np.ascontiguousarray(directions * signs[:, None])


def lower_dimension(space: Eigenspace, X: np.ndarray, limits: Thresholds) -> Eigenspace:
    """Refit from the members at the lowest dimension whose error is still under rho_th2 (3.3.1)."""
    return refit(space, X, limits)


def reconstruction_errors(X: np.ndarray, space: Eigenspace, rows: np.ndarray | None = None) -> np.ndarray:
    """delta_ij of Eq. 1: distance of each posture to its projection onto the eigenspace."""
    points = X if rows is None else X[rows]
    centred = points - space.mean
    squared = np.einsum("ij,ij->i", centred, centred)
    if space.dimension:
        coefficients = centred @ space.basis.T
        squared = squared - np.einsum("ij,ij->i", coefficients, coefficients)
    return np.sqrt(np.maximum(squared, 0.0))


def errors_to_all(X: np.ndarray, spaces: list[Eigenspace]) -> np.ndarray:
    """delta of every posture to every eigenspace, (n_samples, n_spaces), in blocks of matrix products.

    ||x - m||^2 - ||B (x - m)||^2 = ||x||^2 - 2 x.m + ||m||^2 - sum_k (x.b_k - m.b_k)^2, for all the
    eigenspaces of one dimension at once.
    """
    out = np.empty((X.shape[0], len(spaces)))
    norms = np.einsum("ij,ij->i", X, X)
    dims = np.array([s.dimension for s in spaces], dtype=np.int64)
    for d in np.unique(dims):
        columns = np.flatnonzero(dims == d)
        step = max(1, _SCAN_CHUNK_COLUMNS // (d + 1))
        for start in range(0, len(columns), step):
            chunk = columns[start : start + step]
            means = np.stack([spaces[k].mean for k in chunk])  # (m, D)
            squared = norms[:, None] - 2.0 * (X @ means.T) + np.einsum("ij,ij->i", means, means)[None]
            if d:
                bases = np.stack([spaces[k].basis for k in chunk])  # (m, d, D)
                shift = np.einsum("mkd,md->mk", bases, means)
                coefficients = (X @ bases.reshape(-1, X.shape[1]).T).reshape(len(X), len(chunk), d) - shift[None]
                squared -= np.einsum("nmk,nmk->nm", coefficients, coefficients)
            out[:, chunk] = np.sqrt(np.maximum(squared, 0.0))
    return out


@njit(cache=True, nogil=True, fastmath=True)
def _squared_delta(point, mean, basis, centred):
    """delta^2 (Eq. 1) of one posture; ``centred`` is scratch space."""
    squared = 0.0
    for f in range(len(point)):
        centred[f] = point[f] - mean[f]
        squared += centred[f] * centred[f]
    for k in range(basis.shape[0]):
        coefficient = 0.0
        for f in range(len(point)):
            coefficient += basis[k, f] * centred[f]
        squared -= coefficient * coefficient
    return max(squared, 0.0)
