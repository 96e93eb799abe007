"""Non-negative matrix factorisation with sparseness constraints (Hoyer 2004, JMLR 5:1457-1469), as the multimodal
paper uses it.

Hoyer's sparseness of a vector x of n entries: (sqrt(n) - |x|_1 / |x|_2) / (sqrt(n) - 1), 0 for a vector
with all entries equal, 1 for a single non-zero entry. NMF-SC factorises V (samples x features here,
scikit-learn's orientation; Hoyer writes its transpose) as V ~ H W with W >= 0, H >= 0, where each
component (row of W) and/or each component's encodings (column of H) have a prescribed sparseness.

Constrained factors take projected gradient steps; a step is halved until the objective
0.5 ||V - HW||^2 goes down and grown by 1.2 after a success, as in Hoyer's Fig. 5 algorithm, so the
objective never increases. Unconstrained factors take Lee and Seung's multiplicative updates.

The projection (Hoyer's section 3.2) onto {s >= 0, |s|_1 = l1, |s|_2 = l2} is computed in closed form:
its solution is s = alpha * max(x - tau, 0) (the Lagrange conditions of the problem), tau found from
the L1/L2 ratio over the sorted entries, alpha from l1. This is vectorised over many vectors at once;
:func:`hoyer_projection_iterative` is Hoyer's own iterative procedure, kept as the reference it is tested
against.
"""

from __future__ import annotations

import warnings
from numbers import Integral, Real
from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted, check_non_negative, validate_data

_EPS = 1e-12


def sparseness(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Hoyer's sparseness measure (his Eq. 1) along ``axis``."""
    x = np.asarray(x, dtype=float)
    n = x.shape[axis]
    l1 = np.abs(x).sum(axis=axis)
    l2 = np.sqrt((x**2).sum(axis=axis))
    return (np.sqrt(n) - l1 / np.maximum(l2, _EPS)) / (np.sqrt(n) - 1.0)


def l1_for_sparseness(n: int, target: float) -> float:
    """|x|_1 / |x|_2 of an n-vector with Hoyer sparseness ``target``."""
    return np.sqrt(n) - (np.sqrt(n) - 1.0) * target


def hoyer_projection(X: np.ndarray, l1: np.ndarray, l2: np.ndarray) -> np.ndarray:
    """The non-negative vectors nearest to each row of ``X`` with L1 norm ``l1`` and L2 norm ``l2`` (per row)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    rows, n = X.shape
    l1 = np.broadcast_to(np.asarray(l1, dtype=float), (rows,))
    l2 = np.broadcast_to(np.asarray(l2, dtype=float), (rows,))
    ratio2 = np.minimum((l1 / np.maximum(l2, _EPS)) ** 2, n)  # (l1/l2)^2 lies in [1, n]
    u = -np.sort(-X, axis=1)  # descending
    k = np.arange(1, n + 1, dtype=float)[None]
    s = np.cumsum(u, axis=1)
    q = np.cumsum(u**2, axis=1)
    # Support of size k: y_i = u_i - tau (i <= k); (sum y)^2 = r^2 sum y^2 gives
    # k (k - r^2) tau^2 - 2 s (k - r^2) tau + s^2 - r^2 q = 0; the smaller root keeps y > 0.
    r2 = ratio2[:, None]
    gap = k - r2
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = s**2 - k * (s**2 - r2 * q) / gap
        tau = (s - np.sqrt(np.maximum(disc, 0.0))) / k
    upper = u
    lower = np.concatenate([u[:, 1:], np.full((rows, 1), -np.inf)], axis=1)
    valid = (gap > -1e-9) & (disc >= -1e-9 * np.abs(s**2).max(axis=1, keepdims=True)) & (tau < upper) & (tau >= lower)
    degenerate = np.abs(gap) <= 1e-9  # k = r^2: only k = 1 and a maximally sparse target
    tau = np.where(degenerate, lower, tau)
    valid |= degenerate & (k == 1)
    first = np.argmax(valid, axis=1)
    found = valid[np.arange(rows), first]
    chosen = tau[np.arange(rows), first]
    chosen = np.where(np.isfinite(chosen), chosen, u[:, 0] - 1.0)
    y = np.maximum(X - chosen[:, None], 0.0)
    dense = ratio2 >= n * (1.0 - 1e-12)  # sparseness 0: the only such vector has all entries equal
    y[dense] = 1.0
    y_l1 = y.sum(axis=1)
    out = y * (l1 / np.maximum(y_l1, _EPS))[:, None]
    if not np.all(found | dense):
        # Should not happen for finite input; fall back to the iterative procedure row by row.
        for r in np.flatnonzero(~(found | dense)):
            out[r] = hoyer_projection_iterative(X[r], l1[r], l2[r])
    return out


def hoyer_projection_iterative(x: np.ndarray, l1: float, l2: float, max_iter: int = 1000) -> np.ndarray:
    """Hoyer's projection algorithm (section 3.2 of his paper), one vector at a time."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    s = x + (l1 - x.sum()) / n
    zero = np.zeros(n, dtype=bool)
    for _ in range(max_iter):
        m = np.where(zero, 0.0, l1 / (n - zero.sum()))
        w = s - m
        a, b, c = w @ w, 2.0 * m @ w, m @ m - l2**2
        alpha = (-b + np.sqrt(max(b * b - 4 * a * c, 0.0))) / (2 * a) if a > 0 else 0.0
        s = m + alpha * w
        if np.all(s >= 0):
            return s
        zero |= s < 0
        s[zero] = 0.0
        s[~zero] -= (s.sum() - l1) / (n - zero.sum())
    return np.maximum(s, 0.0)


def _project_rows(M: np.ndarray, target: float) -> np.ndarray:
    """Each row to sparseness ``target`` at unchanged L2 norm (Hoyer's choice for the constrained factor)."""
    norms = np.linalg.norm(M, axis=1)
    norms = np.where(norms > _EPS, norms, 1.0)
    return hoyer_projection(M, l1_for_sparseness(M.shape[1], target) * norms, norms)


def _projected_step(M, A, G, target, step, xx):
    """One of Hoyer's projected gradient steps on a factor M (rows x k) of 0.5 ||V - ...||^2, written as
    0.5 (|V|^2 - 2 <A, M> + <M G, M>): H with A = V W^T, G = W W^T, or W^T with A = (H^T V)^T, G = H^T H.
    Each column of M (one component's encodings, or one component) is projected to sparseness ``target``;
    the step is halved until the objective does not rise and grown by 1.2 after a success."""

    def value(M):
        return 0.5 * (xx - 2.0 * np.einsum("ij,ij->", A, M) + np.einsum("ij,ij->", M @ G, M))

    current, gradient = value(M), M @ G - A
    while step >= 1e-200:
        trial = _project_rows((M - step * gradient).T, target).T
        if value(trial) <= current:
            return trial, step * 1.2
        step /= 2.0
    return M, step


class SparseNMF(TransformerMixin, BaseEstimator):
    """NMF with sparseness constraints (Hoyer 2004): V ~ H W, V (n_samples, n_features) >= 0.

    Parameters
    ----------
    n_components : rank.
    sparseness_components : Hoyer sparseness of each component (row of ``components_``), or None.
    sparseness_encodings : Hoyer sparseness of each component's encodings over the samples (column of
        H), or None. Hoyer constrains W's columns and/or H's rows; with V transposed these are the same.
    max_iter, tol : at most ``max_iter`` iterations; stop when the objective improves by less than ``tol``
        (relative) over an iteration.
    random_state : seed of the initial factors.

    Attributes
    ----------
    components_ (n_components, n_features), objective_ (per iteration, 0.5 ||V - HW||^2),
    n_iter_, reconstruction_err_ (Frobenius norm at the end).
    """

    def __init__(
        self,
        n_components: int = 10,
        sparseness_components: float | None = None,
        sparseness_encodings: float | None = 0.7,
        max_iter: int = 200,
        tol: float = 1e-5,
        random_state: int | None = 0,
    ):
        self.n_components = n_components
        self.sparseness_components = sparseness_components
        self.sparseness_encodings = sparseness_encodings
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state

    _parameter_constraints: ClassVar[dict] = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "sparseness_components": [Interval(Real, 0, 1, closed="left"), None],
        "sparseness_encodings": [Interval(Real, 0, 1, closed="left"), None],
        "max_iter": [Interval(Integral, 0, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "random_state": [Interval(Integral, 0, None, closed="left"), None],
    }

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        return tags

    @_fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, X, y=None):
        X = validate_data(self, X, dtype=np.float64)
        check_non_negative(X, "SparseNMF (shift or split the data first)")
        rng = np.random.default_rng(self.random_state)
        n, m = X.shape
        k = self.n_components
        scale = np.sqrt(max(X.mean(), _EPS) / k)
        H = np.abs(rng.standard_normal((n, k))) * scale
        W = np.abs(rng.standard_normal((k, m))) * scale
        sw, sh = self.sparseness_components, self.sparseness_encodings
        if sw is not None:
            W = _project_rows(W, sw)
        if sh is not None:
            H = _project_rows(H.T, sh).T
        xx = float(np.einsum("ij,ij->", X, X))
        step_w = step_h = 1.0

        def objective(H, XWt, WWt):
            return 0.5 * (xx - 2.0 * np.einsum("ij,ij->", XWt, H) + np.einsum("ij,ij->", H @ WWt, H))

        # X W^T and W W^T serve the H step, the objective after the W step and the next H step alike.
        XWt, WWt = X @ W.T, W @ W.T
        history = [objective(H, XWt, WWt)]
        for _ in range(self.max_iter):
            # --- encodings H (n, k), then components W (k, m) ---
            if sh is not None:
                H, step_h = _projected_step(H, XWt, WWt, sh, step_h, xx)
            else:
                H *= XWt / np.maximum(H @ WWt, _EPS)
            HtX, HtH = H.T @ X, H.T @ H
            if sw is not None:
                Wt, step_w = _projected_step(W.T, HtX.T, HtH, sw, step_w, xx)
                W = Wt.T
            else:
                W *= HtX / np.maximum(HtH @ W, _EPS)
            XWt, WWt = X @ W.T, W @ W.T
            history.append(objective(H, XWt, WWt))
            if history[-2] - history[-1] < self.tol * max(history[-2], _EPS):
                break
        else:
            if self.tol > 0 and self.max_iter > 0:  # tol = 0 asks for exactly max_iter iterations
                warnings.warn(
                    f"SparseNMF: the objective still improved by more than tol={self.tol} after max_iter="
                    f"{self.max_iter} iterations",
                    ConvergenceWarning,
                    stacklevel=2,
                )
        if sh is None:
            # Free encodings: return the least-squares ones for the final components (what transform gives),
            # which the multiplicative updates only approach.
            H = nonnegative_encodings(X, W)
            history[-1] = objective(H, X @ W.T, W @ W.T)
        self.components_ = W
        self.objective_ = np.array(history)
        self.n_iter_ = len(history) - 1
        self.reconstruction_err_ = float(np.sqrt(max(2.0 * history[-1], 0.0)))
        return H

    def fit(self, X, y=None):
        self.fit_transform(X)
        return self

    def transform(self, X):
        """Non-negative encodings of new samples with the components fixed (non-negative least squares)."""
        check_is_fitted(self, "components_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return nonnegative_encodings(X, self.components_)

    def inverse_transform(self, H):
        check_is_fitted(self, "components_")
        return np.asarray(H) @ self.components_


def nonnegative_encodings(X: np.ndarray, components: np.ndarray, iterations: int = 500) -> np.ndarray:
    """argmin_{H >= 0} ||X - H W|| for all rows at once (projected gradient with Nesterov momentum).

    scipy's ``nnls`` solves one row at a time; for hundreds of rows and components this accelerated
    projected gradient (FISTA from zero, with adaptive restart) over the whole matrix is much faster and
    reaches the same optimum (tested against nnls).
    """
    W = np.asarray(components, dtype=float)
    WWt, XWt = W @ W.T, X @ W.T
    lipschitz = max(np.linalg.eigvalsh(WWt)[-1], _EPS)
    H = np.zeros((len(X), len(W)))
    Y, t = H.copy(), 1.0
    for _ in range(iterations):
        H_next = np.maximum(Y - (Y @ WWt - XWt) / lipschitz, 0.0)
        if np.einsum("ij,ij->", Y - H_next, H_next - H) > 0:  # momentum points uphill: restart it
            t = 1.0
        t_next = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
        Y = H_next + ((t - 1.0) / t_next) * (H_next - H)
        H, t = H_next, t_next
    return H
