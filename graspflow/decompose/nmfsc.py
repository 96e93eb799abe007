"""Non-negative matrix factorisation with sparseness constraints (Hoyer 2004, JMLR 5:1457-1469), as the multimodal
paper uses it.

Hoyer's sparseness of a vector x of n entries: (sqrt(n) - |x|_1 / |x|_2) / (sqrt(n) - 1), 0 for a vector
with all entries equal, 1 for a single non-zero entry. NMF-SC factorises V (samples x features here,
scikit-learn's orientation; Hoyer writes its transpose) as V ~ H W with W >= 0, H >= 0, where each
component (row of W) and/or each component's encodings (column of H) have a prescribed sparseness.

Both factors are updated by block coordinate descent, each block minimised exactly so the objective
0.5 ||V - HW||^2 never increases: an unconstrained factor one coordinate at a time (HALS, with a few inner
sweeps as in Gillis and Glineur 2012), a constrained factor one component at a time, each component the
nearest point of Hoyer's constraint set to its unconstrained minimiser. That set does not depend on scale
(sparseness is a ratio of norms), so the nearest point is Hoyer's projection at unit L2 norm times its
inner product with the minimiser. Hoyer's own Fig. 5 algorithm takes projected gradient steps instead,
whose step halving converges far more slowly at the multimodal paper's size.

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
from numba import njit
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, check_non_negative, validate_data

from graspflow.decompose.columns import compress_columns, expand_components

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


# The factor updates below minimise, for one factor M (p x k) with the other fixed,
#     0.5 tr(M G M^T) - tr(M B^T)   (= 0.5 ||V - H W||^2 up to a constant),
# with M = H, G = W W^T, B = V W^T for the encodings and M = W^T, G = H^T H, B = V^T H for the components.
# Rows of an unconstrained M are independent non-negative least-squares problems; coordinate descent
# (Cichocki and Phan's HALS, Gillis and Glineur's accelerated form with a few inner sweeps) minimises each
# coordinate exactly in turn, so the objective never rises.


@njit(cache=True, nogil=True)
def _cd_rows(M, grad, G, max_sweeps, rel, floor):
    """Coordinate descent on each row of M >= 0 (in place); ``grad`` = M G - B on entry, kept current.

    A row's sweeps stop after ``max_sweeps``, or once a sweep moves it (sum of d_t^2 G_tt: the squared change
    of its reconstruction) by at most ``rel`` times its first sweep or by at most ``floor[row]``."""
    p, k = M.shape
    for i in range(p):
        m = M[i]
        g = grad[i]
        first = -1.0
        for _ in range(max_sweeps):
            change = 0.0
            for t in range(k):
                gtt = G[t, t]
                if gtt <= 0.0:
                    continue
                new = m[t] - g[t] / gtt
                if new < 0.0:
                    new = 0.0
                d = new - m[t]
                if d != 0.0:
                    m[t] = new
                    row = G[t]
                    for r in range(k):
                        g[r] += d * row[r]
                    change += d * d * gtt
            if first < 0.0:
                first = change
            if change <= rel * first or change <= floor[i]:
                break


@njit(cache=True, nogil=True)
def _unit_hoyer_projection(x, ratio2, out):
    """Hoyer's projection (section 3.2 of his paper) of x onto {u >= 0, |u|_2 = 1, |u|_1^2 = ratio2}, written
    to ``out``; the closed form of :func:`hoyer_projection` for one vector. False if no support is found."""
    n = x.shape[0]
    if ratio2 >= n * (1.0 - 1e-12):  # sparseness 0: all entries equal
        for i in range(n):
            out[i] = 1.0 / np.sqrt(n)
        return True
    u = -np.sort(-x)
    s = 0.0
    q = 0.0
    tau = 0.0
    found = False
    for size in range(1, n + 1):
        v = u[size - 1]
        s += v
        q += v * v
        gap = size - ratio2
        if gap <= 1e-9:
            continue
        disc = s * s - size * (s * s - ratio2 * q) / gap
        if disc < -1e-9 * s * s:
            continue
        tau = (s - np.sqrt(max(disc, 0.0))) / size
        lower = u[size] if size < n else -np.inf
        if tau < v and tau >= lower:
            found = True
            break
    if not found:
        return False
    norm = 0.0
    for i in range(n):
        y = max(x[i] - tau, 0.0)
        out[i] = y
        norm += y * y
    if norm <= 0.0:
        return False
    norm = np.sqrt(norm)
    for i in range(n):
        out[i] /= norm
    return True


@njit(cache=True, nogil=True)
def _cd_sparse_columns(M, S, G, B, ratio2, max_sweeps, rel):
    """Block coordinate descent over the columns of M (in place), each column constrained to Hoyer sparseness
    (|m|_1 / |m|_2)^2 = ``ratio2``; ``S`` = M G on entry, kept current.

    With the other columns fixed the objective in column t is 0.5 G_tt |m_t - g|^2 + const, g = m_t +
    (B_t - S_t) / G_tt. The constraint set is a cone (sparseness does not depend on scale), whose nearest
    point to g is <g, u> u with u Hoyer's projection of g at unit L2 norm (u maximises <g, u> on that
    sphere). A column moves only if that lowers the objective, so it never rises."""
    p, k = M.shape
    g = np.empty(p)
    u = np.empty(p)
    first = -1.0
    for _ in range(max_sweeps):
        change = 0.0
        for t in range(k):
            gtt = G[t, t]
            if gtt <= 0.0:
                continue
            for i in range(p):
                g[i] = M[i, t] + (B[i, t] - S[i, t]) / gtt
            if not _unit_hoyer_projection(g, ratio2, u):
                continue
            scale = 0.0
            gg = 0.0
            old = 0.0
            for i in range(p):
                scale += g[i] * u[i]
                gg += g[i] * g[i]
                old += (M[i, t] - g[i]) ** 2
            if scale <= 0.0 or gg - scale * scale >= old:
                continue
            row = G[t]
            for i in range(p):
                d = scale * u[i] - M[i, t]
                if d != 0.0:
                    M[i, t] += d
                    change += d * d * gtt
                    Si = S[i]
                    for r in range(k):
                        Si[r] += d * row[r]
        if first < 0.0:
            first = change
        if change <= rel * first:
            break


# Inner sweeps per factor update: the encodings' sweeps cost n k^2, little beside the products with V that
# start an outer iteration (n m k), so they run until they move the factor little; the components' sweeps
# cost m k^2 and run fewer (Gillis and Glineur 2012, section 3).
_SWEEPS_ENCODINGS = 10
_SWEEPS_COMPONENTS = 2
_INNER_REL = 1e-2  # a sweep moving the factor by 10 % (squared: 1 %) of the first sweep ends them
# Extrapolation of free components: the first step's weight, its growth after an accepted iteration, the
# growth of its ceiling, and its division after a discarded one.
_BETA_START, _BETA_GROWTH, _BETA_MAX_GROWTH, _BETA_SHRINK = 0.5, 1.01, 1.005, 1.5


class SparseNMF(TransformerMixin, BaseEstimator):
    """NMF with sparseness constraints (Hoyer 2004): V ~ H W, V (n_samples, n_features) >= 0.

    Each factor update is block coordinate descent: an unconstrained factor by coordinates (HALS), a factor
    with a sparseness constraint by whole components, each the nearest point of Hoyer's constraint set to its
    unconstrained minimiser (Hoyer's projection, his section 3.2). Every step minimises the objective
    0.5 ||V - HW||^2 over its block exactly, so the objective never rises. Without constraints this is
    plain NMF.

    Parameters
    ----------
    n_components : rank.
    sparseness_components : Hoyer sparseness of each component (row of ``components_``), or None.
    sparseness_encodings : Hoyer sparseness of each component's encodings over the samples (column of
        H), or None. Hoyer constrains W's columns and/or H's rows; with V transposed these are the same.
    max_iter, tol : at most ``max_iter`` iterations; stop when an iteration lowers the objective by less than
        ``tol`` times the objective at the start (``tol=0``: exactly ``max_iter`` iterations).
    init : ``random`` (from ``random_state``) or ``custom`` (``fit_transform(X, W=..., H=...)``: a warm start).
    random_state : seed of the initial factors.

    Attributes
    ----------
    components_ (n_components, n_features), objective_ (0.5 ||V - HW||^2 at the start and after each kept
    iteration), n_iter_ (iterations run, with discarded extrapolations), reconstruction_err_ (Frobenius norm
    at the end).

    References
    ----------
    Hoyer, P. O. (2004). Non-negative matrix factorization with sparseness constraints. JMLR 5:1457-1469.
    Gillis, N. and Glineur, F. (2012). Accelerated multiplicative updates and hierarchical ALS algorithms
    for nonnegative matrix factorization. Neural Computation 24(4):1085-1105.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.abs(np.random.default_rng(0).normal(size=(30, 12)))
    >>> model = SparseNMF(3, sparseness_encodings=0.5).fit(V)
    >>> model.components_.shape
    (3, 12)
    >>> bool(abs(sparseness(model.fit_transform(V), axis=0) - 0.5).max() < 1e-6)
    True
    """

    def __init__(
        self,
        n_components: int = 10,
        sparseness_components: float | None = None,
        sparseness_encodings: float | None = 0.7,
        max_iter: int = 1000,
        tol: float = 1e-4,
        init: str = "random",
        random_state: int | None = 0,
    ):
        self.n_components = n_components
        self.sparseness_components = sparseness_components
        self.sparseness_encodings = sparseness_encodings
        self.max_iter = max_iter
        self.tol = tol
        self.init = init
        self.random_state = random_state

    _parameter_constraints: ClassVar[dict] = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "sparseness_components": [Interval(Real, 0, 1, closed="left"), None],
        "sparseness_encodings": [Interval(Real, 0, 1, closed="left"), None],
        "max_iter": [Interval(Integral, 0, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "init": [StrOptions({"random", "custom"})],
        "random_state": [Interval(Integral, 0, None, closed="left"), None],
    }

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        return tags

    def _initial_factors(self, X, W, H):
        n, m = X.shape
        k = self.n_components
        if self.init == "custom":
            if W is None or H is None or np.shape(W) != (k, m) or np.shape(H) != (n, k):
                raise ValueError(
                    f"init='custom' needs W of shape {(k, m)} and H of shape {(n, k)}; got "
                    f"{None if W is None else np.shape(W)} and {None if H is None else np.shape(H)}"
                )
            W, H = np.array(W, dtype=np.float64), np.array(H, dtype=np.float64)
            check_non_negative(W, "SparseNMF (initial W)")
            check_non_negative(H, "SparseNMF (initial H)")
            return W, H
        rng = np.random.default_rng(self.random_state)
        scale = np.sqrt(max(X.mean(), _EPS) / k)
        H = np.abs(rng.standard_normal((n, k))) * scale
        W = np.abs(rng.standard_normal((k, m))) * scale
        if self.sparseness_components is not None:
            W = _project_rows(W, self.sparseness_components)
        if self.sparseness_encodings is not None:
            H = _project_rows(H.T, self.sparseness_encodings).T
        return W, H

    @_fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, X, y=None, W=None, H=None):
        X = validate_data(self, X, dtype=np.float64)
        check_non_negative(X, "SparseNMF (shift or split the data first)")
        n, m = X.shape
        W, H = self._initial_factors(X, W, H)
        sw, sh = self.sparseness_components, self.sparseness_encodings
        if sw is None:  # free components: fit the distinct non-zero columns (exact, see compress_columns)
            X, where, scale = compress_columns(X)
            first = np.unique(where, return_index=True)[1][int(where.min() < 0) :]
            W = W[:, first] * scale
        H = np.ascontiguousarray(H)
        Wt = np.ascontiguousarray(W.T)  # (m, k): one feature's loadings contiguous for the sweeps
        if sh is not None:  # a constrained column of zeros has no sparseness: start it from the random init's
            H = _revive_columns(H, sh, np.random.default_rng(self.random_state))
        if sw is not None:
            Wt = _revive_columns(Wt, sw, np.random.default_rng(self.random_state))
        ratio_h = l1_for_sparseness(n, sh) ** 2 if sh is not None else 0.0
        ratio_w = l1_for_sparseness(m, sw) ** 2 if sw is not None else 0.0
        xx = float(np.einsum("ij,ij->", X, X))
        no_floor_h, no_floor_w = np.zeros(n), np.zeros(m)

        def objective(H, XWt, WtW):
            return 0.5 * (xx - 2.0 * np.einsum("ij,ij->", XWt, H) + np.einsum("ij,ij->", H @ WtW, H))

        # Free components are extrapolated after each kept iteration (Ang and Gillis 2019; docs/decompose.md);
        # an extrapolated iteration that would raise the objective is discarded and retaken from the last iterate.
        extrapolate = sw is None
        beta, beta_max = _BETA_START, 1.0
        XWt, WtW = X @ Wt, Wt.T @ Wt
        history, converged = [objective(H, XWt, WtW)], self.max_iter == 0 or self.tol == 0
        Wt_start, XWt_start, WtW_start = Wt, XWt, WtW  # where the next iteration starts, and its products
        iterations = 0
        while iterations < self.max_iter:
            iterations += 1
            H_next = H.copy()
            if sh is not None:
                _cd_sparse_columns(
                    H_next, H_next @ WtW_start, WtW_start, XWt_start, ratio_h, _SWEEPS_ENCODINGS, _INNER_REL
                )
            else:
                _cd_rows(H_next, H_next @ WtW_start - XWt_start, WtW_start, _SWEEPS_ENCODINGS, _INNER_REL, no_floor_h)
            XtH, HtH = X.T @ H_next, H_next.T @ H_next
            Wt_next = Wt_start.copy()
            if sw is not None:
                WHtH = Wt_next @ HtH
                _cd_sparse_columns(Wt_next, WHtH, HtH, XtH, ratio_w, _SWEEPS_COMPONENTS, _INNER_REL)
            else:
                WHtH = Wt_next @ HtH - XtH  # the gradient, kept current by the sweeps
                _cd_rows(Wt_next, WHtH, HtH, _SWEEPS_COMPONENTS, _INNER_REL, no_floor_w)
                WHtH += XtH
            # 0.5 ||V - H W||^2 from the products at hand: tr(W^T H^T H W) = <W^T H^T H, W^T>.
            value = 0.5 * (xx - 2.0 * np.einsum("ij,ij->", XtH, Wt_next) + np.einsum("ij,ij->", WHtH, Wt_next))
            if Wt_start is not Wt and value > history[-1]:
                beta_max, beta = beta, beta / _BETA_SHRINK
                Wt_start, XWt_start, WtW_start = Wt, X @ Wt, Wt.T @ Wt
                continue
            decrease = history[-1] - value
            history.append(value)
            Wt_previous, H, Wt = Wt, H_next, Wt_next
            if extrapolate:
                Wt_start = np.maximum(Wt + beta * (Wt - Wt_previous), 0.0)
                beta, beta_max = min(beta_max, _BETA_GROWTH * beta), min(1.0, _BETA_MAX_GROWTH * beta_max)
            else:
                Wt_start = Wt
            XWt_start, WtW_start = X @ Wt_start, Wt_start.T @ Wt_start
            if not converged and decrease < self.tol * history[0]:
                converged = True
                break
        if not converged:
            warnings.warn(
                f"SparseNMF: an iteration still lowered the objective by more than tol={self.tol} of its start "
                f"after max_iter={self.max_iter} iterations",
                ConvergenceWarning,
                stacklevel=2,
            )
        W = np.ascontiguousarray(Wt.T)
        if sh is None:
            # Free encodings: the least-squares ones for the final components (what transform gives).
            H = nonnegative_encodings(X, W, start=H)
            history[-1] = objective(H, X @ Wt, Wt.T @ Wt)
        if sw is None:
            W = expand_components(W, where, scale)
        self.components_ = W
        self.objective_ = np.array(history)
        self.n_iter_ = iterations
        self.reconstruction_err_ = float(np.sqrt(max(2.0 * history[-1], 0.0)))
        return H

    def fit(self, X, y=None, W=None, H=None):
        self.fit_transform(X, W=W, H=H)
        return self

    def transform(self, X):
        """Non-negative encodings of new samples with the components fixed (non-negative least squares)."""
        check_is_fitted(self, "components_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return nonnegative_encodings(X, self.components_)

    def inverse_transform(self, H):
        check_is_fitted(self, "components_")
        return np.asarray(H) @ self.components_


def _revive_columns(M: np.ndarray, target: float, rng) -> np.ndarray:
    """M with each all-zero column replaced by a random non-negative one of sparseness ``target``, small
    beside the others (a warm start's new components enter with zero weight)."""
    dead = ~(M > 0).any(axis=0)
    if not dead.any():
        return M
    M = M.copy()
    size = max(float(np.abs(M).max()), _EPS) * 1e-6
    fresh = _project_rows(np.abs(rng.standard_normal((int(dead.sum()), len(M)))), target) * size
    M[:, dead] = fresh.T
    return M


# Rows of encodings stop when a sweep changes their reconstruction by at most this fraction of the
# sample's norm (squared: 1e-24): least squares to the last digits a float64 result shows.
_ENCODING_TOL2 = 1e-24


def nonnegative_encodings(
    X: np.ndarray, components: np.ndarray, iterations: int = 5000, start: np.ndarray | None = None
) -> np.ndarray:
    """argmin_{H >= 0} ||X - H W|| for all rows at once: coordinate descent per row (each coordinate
    minimised exactly in turn, as the NMF solver does), from ``start`` or from zero, until a sweep changes a
    row's reconstruction by a negligible fraction of the row (or after ``iterations`` sweeps). Tested
    against scipy's ``nnls``."""
    W = np.asarray(components, dtype=np.float64)
    X = np.asarray(X, dtype=np.float64)
    G, B = W @ W.T, X @ W.T
    H = np.zeros((len(X), len(W))) if start is None else np.array(start, dtype=np.float64, order="C")
    floor = _ENCODING_TOL2 * np.einsum("ij,ij->i", X, X)
    _cd_rows(H, H @ G - B, G, iterations, 0.0, floor)
    return H
