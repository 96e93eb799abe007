"""Multiple Eigenspaces (Leonardis, Bischof and Maver 2002) as adapted to hand postures by seed 000, section 3.

An eigenspace is a mean posture plus ``d`` orthonormal directions of largest variance of its member
postures. The fit grows many small seeds (3.1.1), lets each grow independently (3.1.2.1), keeps every
posture in at most the two eigenspaces that reconstruct it best (3.3.1), selects a subset of eigenspaces
by minimum description length (3.1.2.2 with the savings of 3.3.2), and cycles until none grows; a final
unification (3.3.3) drops the order-0 eigenspaces and gives each posture to one eigenspace at most.

Units: every error (delta, rho) is compared with thresholds that are multiples of ``sigma``. In the MDL
savings the error enters in the data's own units (radians for joint angles), as the paper applies the
constants of its Table 2 to joint-angle data; with errors in units of sigma instead, an order-0 seed
whose RMS error nears sigma would cost more than it saves (1.1 rho/sigma > 1) and be dropped before it
could grow a direction, and no eigenspace of order >= 1 would survive (tried on the lab's postures).

The steps are module-level functions (:func:`grow_once`, :func:`reduce_datapoints`,
:func:`select_eigenspaces`, :func:`unify`) so that tests can pin each one; :class:`MultipleEigenspaces`
strings them together behind scikit-learn's estimator contract.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, ClusterMixin, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

# Eigenspaces whose candidates are searched together in one matrix product (bounds the memory used).
_SCAN_CHUNK_COLUMNS = 256
# Order-0 eigenspaces at least this large search their candidates by blocks instead of the k-d tree.
_TREE_MAX_SIZE = 256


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
    """Table 2 and 3 of seed 000, in the data's units (sigma already applied)."""

    sigma: float
    delta: float  # delta_th: a datapoint may enter below this error
    rho_upgrade: float  # rho_th2: below it the eigenspace is good as it is
    rho_accept: float  # rho_th1: a dimension upgrade is accepted below it
    k3: float  # K3/K0
    k2: float  # K2/K0, cost of one coefficient
    k1: float = 1.0  # K1/K0, cost of one eigendirection (= one posture, seed 000 after Eq. 4)


SIGMA_NORMS = ("mean_variance", "spectral", "frobenius")


def covariance_sigma(X: np.ndarray, scale: float = 0.75, norm: str = "mean_variance") -> float:
    """sigma = scale * sqrt(||Cov(X)||) (Table 3 of seed 000), for a choice of matrix norm.

    ``mean_variance`` (default): trace / n_features, the variance per element of a posture, the same
    per-element view that sets K2/K0 = 1/24. ``spectral`` (the largest eigenvalue) and ``frobenius`` make
    sigma about the spread of the whole data set along its first principal component: on the lab's
    postures that is 49 deg, and every grasp type then falls into a handful of eigenspaces.
    """
    cov = np.atleast_2d(np.cov(X, rowvar=False))
    if norm == "mean_variance":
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


def subspace_from_moments(
    count: int, total: np.ndarray, scatter: np.ndarray, dimension: int
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and top-``dimension`` orthonormal basis (rows) of a set, from its sums."""
    mean, cov = _covariance(count, total, scatter)
    if dimension == 0:  # an order-0 space is its mean
        return mean, np.empty((0, len(mean)))
    vectors = np.linalg.eigh(cov)[1][:, ::-1]
    return mean, vectors[:, :dimension].T.copy()


def _rms_errors(count: int, total: np.ndarray, scatter: np.ndarray, upto: int) -> np.ndarray:
    """rho(0..upto) (Eq. 2): rho(d)^2 is the variance left after the first d directions, d <= min(count-1, D).
    rho(0) needs only the trace (most steps are of order-0 seeds)."""
    mean, cov = _covariance(count, total, scatter)
    if upto == 0:
        return np.array([np.sqrt(max(np.trace(cov), 0.0))])
    values = np.maximum(np.linalg.eigvalsh(cov)[::-1], 0.0)
    tail = np.r_[np.cumsum(values[::-1])[::-1], 0.0][: min(count - 1, len(mean)) + 1]
    return np.sqrt(tail[: upto + 1])


def refit(space: Eigenspace, X: np.ndarray) -> Eigenspace:
    """Recompute sums, mean, basis and rho from the members at the space's dimension."""
    points = X[space.members]
    space.total, space.scatter = points.sum(axis=0), points.T @ points
    space.dimension = min(space.dimension, max(space.size - 1, 0), X.shape[1])
    space.mean, space.basis = subspace_from_moments(space.size, space.total, space.scatter, space.dimension)
    space.rho = float(_rms_errors(space.size, space.total, space.scatter, space.dimension)[space.dimension])
    return space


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


@dataclass(frozen=True)
class PostureBlocks:
    """The postures cut into compact blocks by k-d splits: block ``b`` holds the rows
    ``order[start[b]:start[b + 1]]``, all within ``radii[b]`` of ``centres[b]``."""

    order: np.ndarray
    start: np.ndarray
    centres: np.ndarray
    radii: np.ndarray

    def rows_of(self, blocks: np.ndarray) -> np.ndarray:
        """The rows of the given blocks, concatenated."""
        lengths = self.start[blocks + 1] - self.start[blocks]
        if not len(lengths):
            return np.empty(0, dtype=np.int64)
        shift = np.repeat(self.start[blocks] - np.r_[0, np.cumsum(lengths[:-1])], lengths)
        return self.order[np.arange(lengths.sum()) + shift]


def posture_blocks(X: np.ndarray, leaf_size: int = 64) -> PostureBlocks:
    """Split at the median of the widest coordinate until every block holds at most ``leaf_size`` rows."""
    pending, done = [np.arange(len(X))], []
    while pending:
        rows = pending.pop()
        if len(rows) <= leaf_size:
            done.append(rows)
            continue
        points = X[rows]
        axis = int(np.argmax(points.max(axis=0) - points.min(axis=0)))
        order = np.argsort(points[:, axis], kind="stable")
        half = len(rows) // 2
        pending += [rows[order[:half]], rows[order[half:]]]
    centres = np.stack([X[rows].mean(axis=0) for rows in done])
    radii = np.array([np.sqrt(((X[rows] - c) ** 2).sum(axis=1).max()) for rows, c in zip(done, centres, strict=True)])
    start = np.r_[0, np.cumsum([len(rows) for rows in done])]
    return PostureBlocks(np.concatenate(done), start, centres, radii)


def make_seeds(groups: np.ndarray, scope: int) -> list[Eigenspace]:
    """Seeds of dimension 0 from temporally adjacent postures (3.1.1): consecutive runs of ``scope``
    datapoints inside each group (movement), in the order given; a group's remainder joins its last seed."""
    seeds = []
    boundaries = np.flatnonzero(np.r_[True, groups[1:] != groups[:-1], True])
    for start, stop in itertools.pairwise(boundaries):
        edges = list(range(start, stop, scope))
        if len(edges) > 1 and stop - edges[-1] < scope:
            edges.pop()
        edges.append(stop)
        for a, b in itertools.pairwise(edges):
            seeds.append(Eigenspace(members=np.arange(a, b, dtype=np.int64), dimension=0))
    return seeds


def best_candidates(space: Eigenspace, delta: np.ndarray, limits: Thresholds) -> np.ndarray:
    """The at most ``scope`` (= current size) non-members with the smallest delta, all under delta_th."""
    admissible = delta < limits.delta
    admissible[space.members] = False
    candidates = np.flatnonzero(admissible)
    return _smallest(candidates, delta[candidates], space.size)


def _smallest(rows: np.ndarray, delta: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` rows of smallest ``delta``, in index order (so that growing sums them in one order
    whichever search found them)."""
    if len(rows) > count:
        rows = rows[np.argpartition(delta, count - 1)[:count]]
    return np.sort(rows)


def candidates_for(
    spaces: list[Eigenspace], X: np.ndarray, tree: cKDTree, blocks: PostureBlocks, limits: Thresholds
) -> list[np.ndarray]:
    """:func:`best_candidates` of every space, without scanning every posture. For a small order-0 space
    delta is the distance to its mean, so its nearest non-members come from a k-d tree. Otherwise delta
    is 1-Lipschitz in the posture: a block whose centre lies at delta_c from the space holds no posture
    with delta below delta_c - radius, so only blocks with delta_c - radius < delta_th are scanned
    (large order-0 spaces too: the k-d tree would be asked for thousands of neighbours)."""
    out: list[np.ndarray | None] = [None] * len(spaces)
    by_tree = [s.dimension == 0 and s.size < _TREE_MAX_SIZE for s in spaces]
    marks = np.zeros(len(X) + 1, dtype=bool)  # scratch membership mask (index len(X) = "no neighbour")
    batches: dict[int, list[int]] = {}
    for k in np.flatnonzero(by_tree):
        asked = min(len(X), 1 << int(np.ceil(np.log2(3 * spaces[k].size))))
        batches.setdefault(asked, []).append(k)
    for asked, ks in batches.items():
        distance, index = tree.query(np.stack([spaces[k].mean for k in ks]), k=asked, distance_upper_bound=limits.delta)
        distance, index = distance.reshape(len(ks), -1), index.reshape(len(ks), -1)
        for row, k in enumerate(ks):
            space, d_row, i_row, ask = spaces[k], distance[row], index[row], asked
            while True:  # widen the query until `size` non-members are found or the ball of delta_th is used up
                marks[space.members] = True
                fresh = np.isfinite(d_row) & ~marks[i_row]
                marks[space.members] = False
                if fresh.sum() >= space.size or not np.isfinite(d_row[-1]) or ask == len(X):
                    out[k] = np.sort(i_row[fresh][: space.size])
                    break
                ask = min(len(X), 2 * ask)
                d_row, i_row = tree.query(space.mean, k=ask, distance_upper_bound=limits.delta)
    scanned = np.flatnonzero(~np.array(by_tree, dtype=bool))
    if len(scanned):
        # A relative margin keeps the bound safe against the round-off of the expanded error formula.
        bound = errors_to_all(blocks.centres, [spaces[k] for k in scanned]) - blocks.radii[:, None] * (1 + 1e-9)
        for column, k in enumerate(scanned):
            out[k] = _nearest_to_space(spaces[k], X, blocks, bound[:, column], limits, marks)
    return out


def _nearest_to_space(
    space: Eigenspace, X: np.ndarray, blocks: PostureBlocks, bound: np.ndarray, limits: Thresholds, marks
) -> np.ndarray:
    """The ``size`` non-members of smallest delta < delta_th among the blocks the bound leaves in play."""
    alive = np.flatnonzero(bound < limits.delta)
    marks[space.members] = True
    rows, delta = _errors_in_blocks(X, blocks.order, blocks.start, alive, marks, space.mean, space.basis, limits.delta)
    marks[space.members] = False
    return _smallest(rows, delta, space.size)


@njit(cache=True)
def _errors_in_blocks(X, order, start, alive, skip, mean, basis, threshold):
    """Rows of the ``alive`` blocks, not marked in ``skip``, with delta (Eq. 1) below ``threshold``, and
    their delta: one pass over the rows, without gathering them first."""
    capacity = 0
    for b in alive:
        capacity += start[b + 1] - start[b]
    rows = np.empty(capacity, dtype=np.int64)
    deltas = np.empty(capacity)
    n_features, dimension = X.shape[1], basis.shape[0]
    centred = np.empty(n_features)
    found = 0
    for b in alive:
        for position in range(start[b], start[b + 1]):
            row = order[position]
            if skip[row]:
                continue
            squared = 0.0
            for f in range(n_features):
                centred[f] = X[row, f] - mean[f]
                squared += centred[f] * centred[f]
            for k in range(dimension):
                coefficient = 0.0
                for f in range(n_features):
                    coefficient += basis[k, f] * centred[f]
                squared -= coefficient * coefficient
            delta = np.sqrt(max(squared, 0.0))
            if delta < threshold:
                rows[found] = row
                deltas[found] = delta
                found += 1
    return rows[:found], deltas[:found]


def _sorted_contains(sorted_values: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Which ``queries`` are in the sorted array ``sorted_values`` (binary search, no hashing)."""
    if len(sorted_values) == 0:
        return np.zeros(len(queries), dtype=bool)
    where = np.minimum(np.searchsorted(sorted_values, queries), len(sorted_values) - 1)
    return sorted_values[where] == queries


def grow_once(space: Eigenspace, X: np.ndarray, candidates: np.ndarray, limits: Thresholds) -> str:
    """One growing iteration of one eigenspace (3.1.2.1) with the datapoints chosen to enter it.

    Returns what happened: ``"accepted"`` (grew at its dimension), ``"upgraded"`` (grew with dimension + 1),
    ``"reverted"`` (the new datapoints were discarded and growing stopped) or ``"exhausted"`` (no datapoint
    under delta_th: growing stopped). ``"accepted again"`` / ``"upgraded again"``: it grew, but only by
    postures it had held before and lost in a datapoint reduction (the cycle's stopping rule ignores those).
    """
    if len(candidates) == 0:
        space.growing = False
        return "exhausted"
    points = X[candidates]
    count = space.size + len(candidates)
    total, scatter = space.total + points.sum(axis=0), space.scatter + points.T @ points
    d = space.dimension
    rho = _rms_errors(count, total, scatter, upto=d)
    if rho[d] < limits.rho_upgrade:
        outcome = "accepted"
    else:
        rho = _rms_errors(count, total, scatter, upto=d + 1)
        if len(rho) > d + 1 and rho[d + 1] < limits.rho_accept:
            outcome, d = "upgraded", d + 1
        else:
            space.growing = False
            return "reverted"
    held = space.members if space.held is None else space.held
    space.members = np.sort(np.concatenate([space.members, candidates]))  # candidates are non-members
    space.total, space.scatter, space.dimension, space.rho = total, scatter, d, float(rho[d])
    space.mean, space.basis = subspace_from_moments(count, total, scatter, d)
    novel = candidates[~_sorted_contains(held, candidates)]
    if novel.size:
        space.held = np.sort(np.concatenate([held, novel]))
        return outcome
    return outcome + " again"


def reduce_datapoints(spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds, keep: int = 2) -> list[Eigenspace]:
    """Datapoint reduction (3.3.1): each posture stays in the ``keep`` eigenspaces that reconstruct it best;
    changed eigenspaces are refitted and lowered in dimension while rho stays under rho_th2."""
    if not spaces:
        return spaces
    point = np.concatenate([s.members for s in spaces])
    error = np.concatenate([reconstruction_errors(X, s, s.members) for s in spaces])
    order = np.lexsort((error, point))
    point_sorted = point[order]
    first = np.r_[0, np.flatnonzero(point_sorted[1:] != point_sorted[:-1]) + 1]
    rank = np.arange(len(order)) - np.repeat(first, np.diff(np.r_[first, len(order)]))
    dropped = np.zeros(len(order), dtype=bool)
    dropped[order[rank >= keep]] = True
    # The entries are laid out space by space (members sorted), so each space's slice is contiguous.
    bounds = np.r_[0, np.cumsum([s.size for s in spaces])]
    out = []
    for j, space in enumerate(spaces):
        gone = dropped[bounds[j] : bounds[j + 1]]
        if not gone.any():
            out.append(space)
            continue
        space.members = space.members[~gone]
        if space.size == 0:
            continue
        space.growing = True  # its candidates changed: let it try again in the next cycle
        out.append(lower_dimension(space, X, limits))
    return out


def lower_dimension(space: Eigenspace, X: np.ndarray, limits: Thresholds) -> Eigenspace:
    """Refit from the members at the lowest dimension whose error is still under rho_th2 (3.3.1)."""
    refit(space, X)
    if space.dimension == 0:
        return space
    rho = _rms_errors(space.size, space.total, space.scatter, upto=space.dimension)
    d = min(space.dimension, len(rho) - 1)
    while d > 0 and rho[d - 1] < limits.rho_upgrade:
        d -= 1
    if d != space.dimension:
        space.dimension = d
        refit(space, X)
    return space


def savings_matrix(spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds) -> sp.csr_matrix:
    """The MDL savings matrix C of Eq. 3 (sparse: only eigenspaces that share postures interact).

    Diagonal, Eq. 4 with K2 kept (3.3.2): c_jj = K0 #E_j - K1 d_j - K2 #E_j d_j - K3 #E_j rho_j.
    Off-diagonal, Eq. 7: c_jk = #E_jk (-K0 + K2 d_jk + K3 rho_jk) / 2, rho_jk the larger of the RMS errors
    of the shared postures in E_j and in E_k (the encoding that is not needed), d_jk the larger dimension.
    The halving is because h^T C h counts every pair twice (c_jk and c_kj), as in Leonardis et al.'s
    formulation; without it a shared posture's saving would be taken back twice.
    """
    r = len(spaces)
    n = np.array([s.size for s in spaces], dtype=float)
    d = np.array([s.dimension for s in spaces], dtype=float)
    rho = np.array([s.rho for s in spaces])
    diagonal = n - limits.k1 * d - limits.k2 * n * d - limits.k3 * n * rho
    owner = np.concatenate([np.full(s.size, j) for j, s in enumerate(spaces)])
    point = np.concatenate([s.members for s in spaces])
    error = np.concatenate([reconstruction_errors(X, s, s.members) for s in spaces])
    order = np.lexsort((owner, point))
    owner, point, error = owner[order], point[order], error[order]
    same = np.flatnonzero(point[1:] == point[:-1])  # pairs (after reduction a posture is in <= 2 spaces)
    rows, columns = owner[same], owner[same + 1]
    keys = rows * r + columns
    unique, inverse = np.unique(keys, return_inverse=True)
    count = np.bincount(inverse)
    # rho_jk: the larger of the two RMS errors of the shared postures, in E_j and in E_k.
    rms_j = np.sqrt(np.bincount(inverse, error[same] ** 2) / count)
    rms_k = np.sqrt(np.bincount(inverse, error[same + 1] ** 2) / count)
    largest = np.maximum(rms_j, rms_k)
    dim_pair = np.maximum(d[unique // r], d[unique % r])
    values = count * 0.5 * (-1.0 + limits.k2 * dim_pair + limits.k3 * largest)
    upper = sp.coo_matrix((values, (unique // r, unique % r)), shape=(r, r))
    return (upper + upper.T + sp.diags(diagonal)).tocsr()


def greedy_selection(C: sp.csr_matrix) -> np.ndarray:
    """Greedy maximisation of h^T C h (3.1.2.2): add the eigenspace with the largest gain while it is positive."""
    r = C.shape[0]
    if r == 0:
        return np.empty(0, dtype=np.int64)
    gains = C.diagonal().astype(float).copy()
    chosen = np.zeros(r, dtype=bool)
    off = (C - sp.diags(C.diagonal())).tocsr()
    while True:  # adding j changes every other k's gain by 2 c_jk
        candidates = np.where(chosen, -np.inf, gains)
        j = int(np.argmax(candidates))
        if candidates[j] <= 0.0:
            break
        chosen[j] = True
        row = slice(off.indptr[j], off.indptr[j + 1])
        gains[off.indices[row]] += 2.0 * off.data[row]
    return np.flatnonzero(chosen)


def select_eigenspaces(spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds) -> list[Eigenspace]:
    """Eigenspace selection by MDL (3.1.2.2): the greedy subset of ``spaces`` with the largest savings."""
    if not spaces:
        return spaces
    keep = greedy_selection(savings_matrix(spaces, X, limits))
    return [spaces[j] for j in keep]


def unify(spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds) -> list[Eigenspace]:
    """Final selection and unification (3.3.3): discard order-0 eigenspaces, then give every posture to the
    one eigenspace (among those holding it) that reconstructs it best; as after the datapoint reduction,
    an eigenspace that lost postures is lowered in dimension where the thresholds allow."""
    spaces = [s for s in spaces if s.dimension > 0]
    if not spaces:
        return spaces
    owner = np.concatenate([np.full(s.size, j) for j, s in enumerate(spaces)])
    point = np.concatenate([s.members for s in spaces])
    error = np.concatenate([reconstruction_errors(X, s, s.members) for s in spaces])
    order = np.lexsort((error, point))
    point_sorted = point[order]
    best = order[np.r_[True, point_sorted[1:] != point_sorted[:-1]]]
    out = []
    for j, space in enumerate(spaces):
        members = np.sort(point[best][owner[best] == j])
        if len(members) <= space.dimension:  # too few postures left to span its directions
            continue
        changed = len(members) != space.size
        space.members = members
        space = lower_dimension(space, X, limits) if changed else refit(space, X)
        if space.dimension > 0:
            out.append(space)
    return out


class MultipleEigenspaces(ClusterMixin, TransformerMixin, BaseEstimator):
    """Multiple Eigenspaces: a data-driven set of low-dimensional linear spaces, each with its own dimension.

    Parameters (defaults: seed 000, Tables 2 and 3)
    ----------
    seed_scope : datapoints per seed (temporally adjacent postures of one movement).
    sigma : allowed error level; ``None`` uses ``sigma_scale * sqrt(||Cov(X)||)`` (Table 3).
    sigma_scale : 0.75 (Table 3).
    delta_threshold : delta_th in units of sigma, 2.0.
    rho_upgrade : rho_th2 in units of sigma, 1.2 (a dimension upgrade is tried above it).
    rho_accept : rho_th1 in units of sigma, 1.0 (the upgrade is accepted below it).
    k3 : K3/K0, 1.1.
    k2 : K2/K0; ``None`` = 1 / n_features (1/24 for 24-joint postures, 3.3.2).
    max_cycles : safety bound on grow-reduce-select cycles.
    growth_iterations : growing iterations per cycle; ``None`` grows every eigenspace until it stops.
    tol : the cycle stops when at most ``tol * n_samples`` eigenspaces took a posture they had never held
        and the selection removed none (tol = 0: the paper's "no eigenspace can further be grown"; the
        last cycles before that only shuffle a few postures between order-0 eigenspaces).

    Attributes
    ----------
    sigma_ : the sigma used. means_, bases_ (list of (d, n_features)), dimensions_, members_ (list of index
    arrays), labels_ (eigenspace per training posture, -1 for none), delta_ (each posture's error to the
    eigenspace it belongs to, NaN for none), n_cycles_, history_ (per cycle: eigenspaces before/after
    selection and how many grew).
    """

    def __init__(
        self,
        seed_scope: int = 4,
        sigma: float | None = None,
        sigma_scale: float = 0.75,
        sigma_norm: str = "mean_variance",
        delta_threshold: float = 2.0,
        rho_upgrade: float = 1.2,
        rho_accept: float = 1.0,
        k3: float = 1.1,
        k2: float | None = None,
        max_cycles: int = 200,
        growth_iterations: int | None = None,
        tol: float = 1e-3,
    ):
        self.seed_scope = seed_scope
        self.sigma = sigma
        self.sigma_scale = sigma_scale
        self.sigma_norm = sigma_norm
        self.delta_threshold = delta_threshold
        self.rho_upgrade = rho_upgrade
        self.rho_accept = rho_accept
        self.k3 = k3
        self.k2 = k2
        self.max_cycles = max_cycles
        self.growth_iterations = growth_iterations
        self.tol = tol

    def thresholds(self, X: np.ndarray) -> Thresholds:
        sigma = covariance_sigma(X, self.sigma_scale, self.sigma_norm) if self.sigma is None else float(self.sigma)
        if not sigma > 0:
            raise ValueError("sigma is zero: the postures do not vary")
        return Thresholds(
            sigma=sigma,
            delta=self.delta_threshold * sigma,
            rho_upgrade=self.rho_upgrade * sigma,
            rho_accept=self.rho_accept * sigma,
            k3=self.k3,
            k2=1.0 / X.shape[1] if self.k2 is None else float(self.k2),
        )

    def fit(self, X, y=None, groups=None):
        """Fit on postures ``X`` (n_samples, n_features); ``groups`` labels the movement of each row
        (rows of one movement consecutive and in time order) so that seeds never straddle two movements."""
        X = validate_data(self, X, dtype=np.float64, ensure_min_samples=2)
        if self.seed_scope < 1:
            raise ValueError(f"seed_scope must be >= 1, got {self.seed_scope}")
        groups = np.zeros(len(X), dtype=np.int64) if groups is None else np.asarray(groups)
        if len(groups) != len(X):
            raise ValueError(f"groups has {len(groups)} entries for {len(X)} postures")
        limits = self.thresholds(X)
        tree, blocks = cKDTree(X), posture_blocks(X)
        spaces = [refit(s, X) for s in make_seeds(groups, self.seed_scope)]
        history = []
        for _cycle in range(self.max_cycles):
            counts: dict[str, int] = {}
            grew = 0
            for _step in range(self.growth_iterations or 10**9):
                growing = [s for s in spaces if s.growing]
                if not growing:
                    break
                chosen = candidates_for(growing, X, tree, blocks, limits)
                outcomes = [grow_once(s, X, c, limits) for s, c in zip(growing, chosen, strict=True)]
                for o in outcomes:
                    counts[o] = counts.get(o, 0) + 1
                grew += sum(o in ("accepted", "upgraded") for o in outcomes)  # took a posture never held
            before = len(spaces)
            spaces = reduce_datapoints(spaces, X, limits)
            spaces = select_eigenspaces(spaces, X, limits)
            history.append(
                {
                    "outcomes": counts,
                    "dimensions": np.bincount([s.dimension for s in spaces]).tolist(),
                    "spaces_before_selection": before,
                    "spaces_after_selection": len(spaces),
                }
            )
            removed = before - len(spaces)
            # Stop when (almost) no eigenspace took a posture it never held and the selection removed
            # none: a cycle that only re-grows postures lost in a reduction still lets the selection see
            # (and drop) eigenspaces that have become redundant. Each cycle adds postures or removes a
            # space, so the loop ends.
            if grew <= self.tol * len(X) and removed == 0:
                break
        spaces = unify(spaces, X, limits)
        self.sigma_ = limits.sigma
        self.thresholds_ = limits
        self.n_cycles_ = len(history)
        self.history_ = history
        self._set_spaces(spaces, X)
        return self

    def _set_spaces(self, spaces: list[Eigenspace], X: np.ndarray) -> None:
        self.means_ = [s.mean for s in spaces]
        self.bases_ = [s.basis for s in spaces]
        self.dimensions_ = np.array([s.dimension for s in spaces], dtype=np.int64)
        self.members_ = [s.members for s in spaces]
        self.rho_ = np.array([s.rho for s in spaces])
        self.labels_ = np.full(len(X), -1, dtype=np.int64)
        self.delta_ = np.full(len(X), np.nan)
        for j, space in enumerate(spaces):
            self.labels_[space.members] = j
            self.delta_[space.members] = reconstruction_errors(X, space, space.members)

    @property
    def n_eigenspaces_(self) -> int:
        check_is_fitted(self, "means_")
        return len(self.means_)

    def _spaces(self) -> list[Eigenspace]:
        return [
            Eigenspace(members=m, dimension=int(d), mean=mu, basis=b)
            for m, d, mu, b in zip(self.members_, self.dimensions_, self.means_, self.bases_, strict=True)
        ]

    def errors(self, X) -> np.ndarray:
        """delta of each posture to each eigenspace, (n_samples, n_eigenspaces)."""
        check_is_fitted(self, "means_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        if not self.means_:
            return np.empty((len(X), 0))
        return errors_to_all(X, self._spaces())

    def predict(self, X) -> np.ndarray:
        """The eigenspace that reconstructs each posture best; -1 where even the best error is >= delta_th."""
        delta = self.errors(X)
        if delta.shape[1] == 0:
            return np.full(len(delta), -1, dtype=np.int64)
        best = np.argmin(delta, axis=1)
        return np.where(delta[np.arange(len(delta)), best] < self.thresholds_.delta, best, -1)

    def transform(self, X) -> np.ndarray:
        """Coordinates of each posture in its predicted eigenspace, (n_samples, max dimension), NaN-padded."""
        X = np.asarray(X, dtype=np.float64)
        labels = self.predict(X)
        width = int(self.dimensions_.max()) if len(self.dimensions_) else 0
        out = np.full((len(X), width), np.nan)
        for j in np.unique(labels[labels >= 0]):
            rows = labels == j
            out[rows, : self.dimensions_[j]] = (X[rows] - self.means_[j]) @ self.bases_[j].T
        return out

    def inverse_transform(self, coordinates, labels) -> np.ndarray:
        """Postures at ``coordinates`` in eigenspaces ``labels`` (the reconstruction x-hat of Eq. 1)."""
        coordinates = np.atleast_2d(np.asarray(coordinates, dtype=float))
        labels = np.asarray(labels)
        out = np.empty((len(labels), self.n_features_in_))
        for i, j in enumerate(labels):
            d = self.dimensions_[j]
            out[i] = self.means_[j] + coordinates[i, :d] @ self.bases_[j]
        return out
