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
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from joblib import effective_n_jobs
from numba import njit
from sklearn.base import BaseEstimator, ClusterMixin, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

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
        space.basis, space.rho = vectors[:, ::-1][:, :d].T.copy(), float(rho[d])
    if d == 0:  # an order-0 space is its mean; rho(0) needs only the trace
        space.basis, space.rho = np.empty((0, X.shape[1])), float(np.sqrt(max(np.trace(cov), 0.0)))
    space.dimension = d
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
    ``order[start[b]:start[b + 1]]``, all within ``radii[b]`` of ``centres[b]``; ``points`` are the postures
    in that order, so that a block's postures are read from contiguous memory."""

    order: np.ndarray
    start: np.ndarray
    centres: np.ndarray
    radii: np.ndarray
    points: np.ndarray
    position: np.ndarray  # where each row sits in ``order``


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
    order = np.concatenate(done)
    position = np.empty_like(order)
    position[order] = np.arange(len(order))
    return PostureBlocks(order, start, centres, radii, np.ascontiguousarray(X[order]), position)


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
    if len(candidates) > space.size:
        candidates = candidates[np.argpartition(delta[candidates], space.size - 1)[: space.size]]
    return np.sort(candidates)


def candidates_for(space: Eigenspace, X: np.ndarray, blocks: PostureBlocks, limits: Thresholds) -> np.ndarray:
    """:func:`best_candidates` of one space without scanning every posture (the compiled search that
    :func:`grow` uses)."""
    members = np.zeros(len(X), dtype=bool)
    members[blocks.position[space.members]] = True
    return _block_candidates(
        blocks.points, blocks.order, blocks.start, blocks.centres, blocks.radii, members, space.mean, space.basis,
        limits.delta, space.size,
    )  # fmt: skip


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


@njit(cache=True, nogil=True)
def _block_candidates(points, order, start, centres, radii, skip, mean, basis, threshold, count):
    """The ``count`` rows with the smallest delta below ``threshold``, in index order, among the postures
    not marked in ``skip``, by a best-first search over the blocks. delta is 1-Lipschitz in the posture,
    so no posture of a block whose centre lies at delta_c from the space is closer than delta_c - radius:
    blocks are read in the order of that bound, until it reaches the threshold or the count-th smallest
    delta found. ``points`` are the postures in block order (``points[i]`` is row ``order[i]``), and
    ``skip`` is indexed the same way, so that a block is read from contiguous memory."""
    centred = np.empty(points.shape[1])
    bounds = np.empty(len(radii))
    for b in range(len(radii)):
        bounds[b] = np.sqrt(_squared_delta(centres[b], mean, basis, centred)) - radii[b] - 1e-9  # round-off
    near = np.flatnonzero(bounds < threshold)
    near = near[np.argsort(bounds[near])]
    heap_squared = np.empty(count)  # squared deltas: the same order, no root per posture
    heap_row = np.empty(count, dtype=np.int64)
    n, limit = 0, threshold * threshold
    for b in near:
        if n == count and bounds[b] >= np.sqrt(heap_squared[0]):
            break
        for position in range(start[b], start[b + 1]):
            if skip[position]:
                continue
            squared = _squared_delta(points[position], mean, basis, centred)
            if squared < limit and (n < count or squared < heap_squared[0]):
                n = _offer(heap_squared, heap_row, n, squared, order[position])
    return np.sort(heap_row[:n])


@njit(cache=True, nogil=True)
def _offer(heap_value, heap_row, n, value, row):
    """Put (value, row) into a max-heap of capacity len(heap_value) holding n entries, dropping the
    largest when full; returns the new count."""
    if n < len(heap_value):  # sift up from the end
        k = n
        n += 1
        while k > 0 and heap_value[(k - 1) // 2] < value:
            heap_value[k], heap_row[k] = heap_value[(k - 1) // 2], heap_row[(k - 1) // 2]
            k = (k - 1) // 2
    else:  # replace the largest and sift down
        k = 0
        while 2 * k + 1 < n:
            child = 2 * k + 1
            if child + 1 < n and heap_value[child + 1] > heap_value[child]:
                child += 1
            if heap_value[child] <= value:
                break
            heap_value[k], heap_row[k] = heap_value[child], heap_row[child]
            k = child
    heap_value[k], heap_row[k] = value, row
    return n


def _sorted_contains(sorted_values: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Which ``queries`` are in the sorted array ``sorted_values`` (binary search, no hashing)."""
    if len(sorted_values) == 0:
        return np.zeros(len(queries), dtype=bool)
    where = np.minimum(np.searchsorted(sorted_values, queries), len(sorted_values) - 1)
    return sorted_values[where] == queries


_ACCEPTED, _UPGRADED, _REVERTED = 0, 1, 2


@njit(cache=True)
def _grown(X, rows, count, total, scatter, dimension, rho_upgrade, rho_accept):
    """The accept / upgrade / revert test of 3.1.2.1 for ``rows`` entering a space of ``count`` members
    with sums ``total`` and ``scatter`` at ``dimension``: returns (code, new sums, dimension, rho, mean,
    basis). rho(d)^2 (Eq. 2) is the variance left after the first d principal directions; an order-0
    space needs only the trace, so most steps (of seeds) take no eigendecomposition."""
    n_features = X.shape[1]
    entering = X[rows]
    total = total + entering.sum(axis=0)
    scatter = scatter + entering.T @ entering
    n = count + len(rows)
    mean = total / n
    covariance = scatter / n - np.outer(mean, mean)
    empty = np.empty((0, n_features))
    if dimension == 0:
        rho = np.sqrt(max(np.trace(covariance), 0.0))
        if rho < rho_upgrade:
            return _ACCEPTED, total, scatter, 0, rho, mean, empty
    values, vectors = np.linalg.eigh(covariance)  # ascending
    rho = rho_by_dimension(values)
    code, d = _ACCEPTED, dimension
    if dimension == 0 or not rho[dimension] < rho_upgrade:
        # rho(d) >= rho_th2: try one more direction, accepted if it brings rho under rho_th1
        if dimension + 1 <= min(n - 1, n_features) and rho[dimension + 1] < rho_accept:
            code, d = _UPGRADED, dimension + 1
        else:
            return _REVERTED, total, scatter, dimension, 0.0, mean, empty
    basis = np.empty((d, n_features))
    for k in range(d):
        basis[k] = vectors[:, n_features - 1 - k]
    return code, total, scatter, d, rho[d], mean, basis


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
    code, total, scatter, d, rho, mean, basis = _grown(
        X, candidates, space.size, space.total, space.scatter, space.dimension, limits.rho_upgrade, limits.rho_accept
    )
    if code == _REVERTED:
        space.growing = False
        return "reverted"
    outcome = "upgraded" if code == _UPGRADED else "accepted"
    held = space.members if space.held is None else space.held
    space.members = np.sort(np.concatenate([space.members, candidates]), kind="stable")  # two sorted runs
    space.total, space.scatter, space.dimension, space.rho = total, scatter, d, rho
    space.mean, space.basis = mean, basis
    novel = candidates[~_sorted_contains(held, candidates)]
    if novel.size:
        space.held = np.sort(np.concatenate([held, novel]))
        return outcome
    return outcome + " again"


OUTCOMES = ("accepted", "upgraded", "reverted", "exhausted", "accepted again", "upgraded again")
_EXHAUSTED, _AGAIN = 3, 4  # outcome codes after _ACCEPTED, _UPGRADED, _REVERTED; "again" = code + _AGAIN


def grow(
    space: Eigenspace, X: np.ndarray, blocks: PostureBlocks, limits: Thresholds, max_steps: int | None = None
) -> dict[str, int]:
    """Grow one eigenspace until it stops (3.1.2.1), or for at most ``max_steps`` iterations: each takes
    :func:`candidates_for` and applies :func:`grow_once`'s test, all in compiled code. A space grows
    independently of the others, so spaces can grow in parallel threads (the kernel releases the GIL).
    Returns how many iterations ended with each of :data:`OUTCOMES`."""
    if len(getattr(_scratch, "inside", ())) != len(X):
        _scratch.inside, _scratch.seen = np.zeros(len(X), dtype=np.bool_), np.zeros(len(X), dtype=np.bool_)
    inside, seen = _scratch.inside, _scratch.seen
    held = space.members if space.held is None else space.held
    members, held, total, scatter, dimension, rho, mean, basis, counts, stopped = _grow_until_stopped(
        X, blocks.points, blocks.order, blocks.position, blocks.start, blocks.centres, blocks.radii, inside, seen,
        space.members, held, space.total, space.scatter, space.dimension, space.rho, space.mean, space.basis,
        limits.delta, limits.rho_upgrade, limits.rho_accept, 2**62 if max_steps is None else max_steps,
    )  # fmt: skip
    space.members, space.held, space.total, space.scatter = members, held, total, scatter
    space.dimension, space.rho, space.mean, space.basis = int(dimension), float(rho), mean, basis
    space.growing = not stopped
    return dict(zip(OUTCOMES, counts.tolist(), strict=True))


_scratch = threading.local()  # per thread: membership masks that the growing kernel leaves cleared


@njit(cache=True, nogil=True)
def _grow_until_stopped(
    X, points, order, position, start, centres, radii, inside, seen, members, held, total, scatter, dimension, rho,
    mean, basis, delta_th, rho_upgrade, rho_accept, max_steps,
):  # fmt: skip
    inside[position[members]] = True  # by position in block order, as the search reads it
    seen[held] = True
    counts = np.zeros(6, dtype=np.int64)
    entered, novel = [members], [held]  # sorted arrays whose union is the new members / held postures
    size, stopped = len(members), False
    for _ in range(max_steps):
        chosen = _block_candidates(points, order, start, centres, radii, inside, mean, basis, delta_th, size)
        if len(chosen) == 0:
            counts[_EXHAUSTED] += 1
            stopped = True
            break
        step = _grown(X, chosen, size, total, scatter, dimension, rho_upgrade, rho_accept)
        if step[0] == _REVERTED:
            counts[_REVERTED] += 1
            stopped = True
            break
        code, total, scatter, dimension, rho, mean, basis = step
        first_time = np.array([not seen[row] for row in chosen])
        inside[position[chosen]] = True
        seen[chosen] = True
        entered.append(chosen)
        fresh = first_time.any()
        if fresh:
            novel.append(chosen[first_time])
        counts[code if fresh else code + _AGAIN] += 1
        size += len(chosen)
    members, held = _sorted_union(entered), _sorted_union(novel)
    inside[position[members]] = False
    seen[held] = False
    return members, held, total, scatter, dimension, rho, mean, basis, counts, stopped


@njit(cache=True, nogil=True)
def _sorted_union(parts):
    """The sorted concatenation of disjoint index arrays."""
    out = np.empty(sum([len(part) for part in parts]), dtype=np.int64)
    at = 0
    for part in parts:
        out[at : at + len(part)] = part
        at += len(part)
    return np.sort(out)


def _stacked(spaces: list[Eigenspace]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Means, bases (zero-padded to the largest dimension) and dimensions of ``spaces``, for the kernels."""
    width = max(s.dimension for s in spaces)
    bases = np.zeros((len(spaces), width, len(spaces[0].mean)))
    for j, space in enumerate(spaces):
        bases[j, : space.dimension] = space.basis
    dims = np.array([s.dimension for s in spaces], dtype=np.int64)
    return np.stack([s.mean for s in spaces]), bases, dims


def member_errors(spaces: list[Eigenspace], X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (eigenspace, member) pair, laid out space by space: the owner's index, the posture and its
    delta (Eq. 1), in one compiled pass."""
    sizes = np.array([s.size for s in spaces], dtype=np.int64)
    owner = np.repeat(np.arange(len(spaces)), sizes)
    point = np.concatenate([s.members for s in spaces])
    return owner, point, _pair_errors(X, point, owner, *_stacked(spaces))


@njit(cache=True, nogil=True)
def _pair_errors(X, point, owner, means, bases, dims):
    out = np.empty(len(point))
    centred = np.empty(X.shape[1])
    for i in range(len(point)):
        j = owner[i]
        out[i] = np.sqrt(_squared_delta(X[point[i]], means[j], bases[j, : dims[j]], centred))
    return out


@njit(cache=True, nogil=True)
def _best_pairs(X, point, offsets, lo, hi, means, bases, dims, keep):
    """For the pairs ``lo:hi`` (pair i: posture point[i] in the space j with offsets[j] <= i < offsets[j + 1]),
    each posture's ``keep`` smallest deltas and their pairs, in order (ties: the earlier pair)."""
    best_error = np.full((len(X), keep), np.inf)
    best_pair = np.full((len(X), keep), -1, dtype=np.int64)
    centred = np.empty(X.shape[1])
    j = np.searchsorted(offsets, lo, side="right") - 1
    for i in range(lo, hi):
        while i >= offsets[j + 1]:
            j += 1
        p = point[i]
        e = np.sqrt(_squared_delta(X[p], means[j], bases[j, : dims[j]], centred))  # as member_errors
        if e < best_error[p, keep - 1]:
            k = keep - 1
            while k > 0 and best_error[p, k - 1] > e:
                best_error[p, k], best_pair[p, k] = best_error[p, k - 1], best_pair[p, k - 1]
                k -= 1
            best_error[p, k], best_pair[p, k] = e, i
    return best_error, best_pair


@njit(cache=True, nogil=True)
def _merged_best(error_a, pair_a, error_b, pair_b):
    """Merge two per-posture best lists, ``a`` from pairs before ``b``'s (so ``a`` wins ties)."""
    keep = error_a.shape[1]
    error, pair = np.empty_like(error_a), np.empty_like(pair_a)
    for p in range(len(error_a)):
        ia = ib = 0
        for k in range(keep):
            if error_a[p, ia] <= error_b[p, ib]:
                error[p, k], pair[p, k] = error_a[p, ia], pair_a[p, ia]
                ia += 1
            else:
                error[p, k], pair[p, k] = error_b[p, ib], pair_b[p, ib]
                ib += 1
    return error, pair


def best_memberships(spaces: list[Eigenspace], X: np.ndarray, keep: int, threads: int) -> list[np.ndarray]:
    """For each eigenspace, which of its members it reconstructs among the ``keep`` best of all eigenspaces
    holding that posture (ties: the earlier eigenspace). The (eigenspace, member) pairs are cut into
    ``threads`` ranges whose per-posture best lists are merged; no error is stored per pair (about
    2 x 10^8 pairs in the first cycle at 100,000 postures)."""
    point = np.concatenate([s.members for s in spaces])
    offsets = np.r_[0, np.cumsum([s.size for s in spaces])].astype(np.int64)
    means, bases, dims = _stacked(spaces)
    cuts = np.linspace(0, len(point), threads + 1).astype(np.int64)

    def part(k):
        return _best_pairs(X, point, offsets, cuts[k], cuts[k + 1], means, bases, dims, keep)

    with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
        parts = list((pool.map if pool else map)(part, range(threads)))
    error, pair = parts[0]
    for other in parts[1:]:
        error, pair = _merged_best(error, pair, *other)
    kept = np.zeros(len(point), dtype=bool)
    kept[pair[pair >= 0]] = True
    return np.split(kept, offsets[1:-1])  # the pairs are laid out space by space


def reduce_datapoints(
    spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds, keep: int = 2, n_jobs: int | None = None
) -> list[Eigenspace]:
    """Datapoint reduction (3.3.1): each posture stays in the ``keep`` eigenspaces that reconstruct it best;
    changed eigenspaces are refitted and lowered in dimension while rho stays under rho_th2. ``n_jobs``
    threads share the error computation (the result does not depend on it)."""
    if not spaces:
        return spaces
    out = []
    for space, kept in zip(spaces, best_memberships(spaces, X, keep, effective_n_jobs(n_jobs)), strict=True):
        if kept.all():
            out.append(space)
            continue
        space.members = space.members[kept]
        if space.size == 0:
            continue
        space.growing = True  # its candidates changed: let it try again in the next cycle
        out.append(lower_dimension(space, X, limits))
    return out


def lower_dimension(space: Eigenspace, X: np.ndarray, limits: Thresholds) -> Eigenspace:
    """Refit from the members at the lowest dimension whose error is still under rho_th2 (3.3.1)."""
    return refit(space, X, limits)


def savings_matrix(spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds) -> sp.csr_matrix:
    """The MDL savings matrix C of Eq. 3 (sparse: only eigenspaces that share postures interact).

    Diagonal, Eq. 4 with K2 kept (3.3.2): c_jj = K0 #E_j - K1 d_j - K2 #E_j d_j - K3 #E_j rho_j.
    Off-diagonal, Eq. 7: c_jk = #E_jk (-K0 + K2 d_jk + K3 rho_jk) / 2. When both eigenspaces are kept, each
    shared posture needs only one of its two encodings, so c_jk gives back the costlier one: d_jk and rho_jk
    (the RMS error of the shared postures, "the maximal error ... w.r.t. E_j and E_k") belong to the same
    eigenspace, the one whose K2 d + K3 rho is larger. Taking d_jk and rho_jk from different eigenspaces
    would give back more than was paid: a 1-D strip of n postures lying inside a 2-D eigenspace would gain
    at least n K2 - K1 by staying.
    The halving is because h^T C h counts every pair twice (c_jk and c_kj), as in Leonardis et al.'s
    formulation; without it a shared posture's saving would be taken back twice.
    """
    r = len(spaces)
    n = np.array([s.size for s in spaces], dtype=float)
    d = np.array([s.dimension for s in spaces], dtype=float)
    rho = np.array([s.rho for s in spaces])
    diagonal = n - limits.k1 * d - limits.k2 * n * d - limits.k3 * n * rho
    owner, point, error = member_errors(spaces, X)
    order = np.lexsort((owner, point))
    owner, point, error = owner[order], point[order], error[order]
    same = np.flatnonzero(point[1:] == point[:-1])  # pairs (after reduction a posture is in <= 2 spaces)
    rows, columns = owner[same], owner[same + 1]
    keys = rows * r + columns
    unique, inverse = np.unique(keys, return_inverse=True)
    count = np.bincount(inverse)
    rms_j = np.sqrt(np.bincount(inverse, error[same] ** 2) / count)
    rms_k = np.sqrt(np.bincount(inverse, error[same + 1] ** 2) / count)
    # Per shared posture, the cost of its encoding in E_j and in E_k (coefficients and error).
    cost_j = limits.k2 * d[unique // r] + limits.k3 * rms_j
    cost_k = limits.k2 * d[unique % r] + limits.k3 * rms_k
    values = count * 0.5 * (-1.0 + np.maximum(cost_j, cost_k))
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
    owner, point, error = member_errors(spaces, X)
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
    n_jobs : threads that grow eigenspaces in parallel (joblib's convention: None = 1, -1 = all cores);
        the result does not depend on it.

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
        n_jobs: int | None = None,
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
        self.n_jobs = n_jobs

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
        blocks = posture_blocks(X)
        spaces = [refit(s, X) for s in make_seeds(groups, self.seed_scope)]
        history = []
        threads = effective_n_jobs(self.n_jobs)
        with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
            for _cycle in range(self.max_cycles):
                growing = [s for s in spaces if s.growing]
                grown = (pool.map if pool else map)(
                    lambda s: grow(s, X, blocks, limits, self.growth_iterations), growing
                )
                counts = {o: 0 for o in OUTCOMES}
                for outcome in grown:
                    for o, c in outcome.items():
                        counts[o] += c
                before = len(spaces)
                spaces = reduce_datapoints(spaces, X, limits, n_jobs=self.n_jobs)
                spaces = select_eigenspaces(spaces, X, limits)
                history.append(
                    {
                        "outcomes": {o: c for o, c in counts.items() if c},
                        "dimensions": np.bincount([s.dimension for s in spaces]).tolist(),
                        "spaces_before_selection": before,
                        "spaces_after_selection": len(spaces),
                    }
                )
                # Stop when (almost) no eigenspace took a posture it never held and the selection removed
                # none: a cycle that only re-grows postures lost in a reduction still lets the selection see
                # (and drop) eigenspaces that have become redundant. Each cycle adds postures or removes a
                # space, so the loop ends.
                grew = counts["accepted"] + counts["upgraded"]  # iterations that took a posture never held
                if grew <= self.tol * len(X) and before == len(spaces):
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
