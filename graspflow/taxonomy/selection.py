"""Choosing among grown eigenspaces (the eigenspaces paper, 3.1.2.2 and 3.3): datapoint reduction, MDL selection,
unification.

Each posture stays in at most the two eigenspaces that reconstruct it best (3.3.1); a subset of eigenspaces
is chosen by minimum description length (Eq. 3-7 with the savings of 3.3.2); at the end each posture goes
to one eigenspace at most and the order-0 eigenspaces are dropped (3.3.3).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext

import numpy as np
import scipy.sparse as sp
from joblib import effective_n_jobs
from numba import njit

from graspflow.taxonomy.subspaces import (
    TIE_TOLERANCE,
    Eigenspace,
    Thresholds,
    _squared_delta,
    errors_to_all,
    lower_dimension,
    refit,
)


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
def _best_pairs(n_postures, offsets, lo, hi, twin, twin_offsets, twin_point, twin_error, keep, tie):
    """For the pairs ``lo:hi`` (pair i: member i - offsets[j] of the space j with offsets[j] <= i <
    offsets[j + 1]), each posture's ``keep`` smallest deltas and their pairs, in order (deltas within ``tie``:
    the earlier pair). Space j's members and their deltas are those of its twin group ``twin[j]``:
    ``twin_point`` and ``twin_error`` from ``twin_offsets[twin[j]]`` on."""
    best_error = np.full((n_postures, keep), np.inf)
    best_pair = np.full((n_postures, keep), -1, dtype=np.int64)
    j = np.searchsorted(offsets, lo, side="right") - 1
    for i in range(lo, hi):
        while i >= offsets[j + 1]:
            j += 1
        at = twin_offsets[twin[j]] + i - offsets[j]
        p, e = twin_point[at], twin_error[at]
        if e < best_error[p, keep - 1] - tie:
            k = keep - 1
            while k > 0 and best_error[p, k - 1] > e + tie:
                best_error[p, k], best_pair[p, k] = best_error[p, k - 1], best_pair[p, k - 1]
                k -= 1
            best_error[p, k], best_pair[p, k] = e, i
    return best_error, best_pair


@njit(cache=True, nogil=True)
def _merged_best(error_a, pair_a, error_b, pair_b, tie):
    """Merge two per-posture best lists, ``a`` from pairs before ``b``'s (so ``a`` wins ties)."""
    keep = error_a.shape[1]
    error, pair = np.empty_like(error_a), np.empty_like(pair_a)
    for p in range(len(error_a)):
        ia = ib = 0
        for k in range(keep):
            if error_a[p, ia] <= error_b[p, ib] + tie:
                error[p, k], pair[p, k] = error_a[p, ia], pair_a[p, ia]
                ia += 1
            else:
                error[p, k], pair[p, k] = error_b[p, ib], pair_b[p, ib]
                ib += 1
    return error, pair


def best_memberships(
    spaces: list[Eigenspace], X: np.ndarray, keep: int, threads: int, tie: float = 0.0
) -> list[np.ndarray]:
    """For each eigenspace, which of its members it reconstructs among the ``keep`` best of all eigenspaces
    holding that posture (deltas within ``tie``: the earlier eigenspace). The (eigenspace, member) pairs are cut into
    ``threads`` ranges whose per-posture best lists are merged; no error is stored per pair (about
    2 x 10^8 pairs in the first cycle at 100,000 postures). Eigenspaces that share their arrays (twins from
    :func:`~graspflow.taxonomy.subspaces.refit_all`) share their members' deltas, computed once."""
    twins: dict[tuple[int, int, int], int] = {}
    twin = np.empty(len(spaces), dtype=np.int64)
    distinct = []
    for j, space in enumerate(spaces):
        twin[j] = twins.setdefault((id(space.members), id(space.mean), id(space.basis)), len(distinct))
        if twin[j] == len(distinct):
            distinct.append(space)
    _, twin_point, twin_error = member_errors(distinct, X)
    twin_offsets = np.r_[0, np.cumsum([s.size for s in distinct])].astype(np.int64)
    offsets = np.r_[0, np.cumsum([s.size for s in spaces])].astype(np.int64)
    cuts = np.linspace(0, offsets[-1], threads + 1).astype(np.int64)

    def part(k):
        return _best_pairs(len(X), offsets, cuts[k], cuts[k + 1], twin, twin_offsets, twin_point, twin_error, keep, tie)

    with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
        parts = list((pool.map if pool else map)(part, range(threads)))
    error, pair = parts[0]
    for other in parts[1:]:
        error, pair = _merged_best(error, pair, *other, tie)
    kept = np.zeros(offsets[-1], dtype=bool)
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
    for space, kept in zip(
        spaces, best_memberships(spaces, X, keep, effective_n_jobs(n_jobs), limits.tie), strict=True
    ):
        if kept.all():
            out.append(space)
            continue
        space.members = space.members[kept]
        if space.size == 0:
            continue
        space.growing = True  # its candidates changed: let it try again in the next cycle
        out.append(lower_dimension(space, X, limits))
    return out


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
    tie = TIE_TOLERANCE * max(1.0, float(np.abs(gains).max()))
    chosen = np.zeros(r, dtype=bool)
    off = (C - sp.diags(C.diagonal())).tocsr()
    while True:  # adding j changes every other k's gain by 2 c_jk
        candidates = np.where(chosen, -np.inf, gains)
        best = candidates.max()
        if best <= tie:  # a gain within rounding of zero is none (a duplicate of a chosen order-0 space)
            break
        j = int(np.flatnonzero(candidates >= best - tie)[0])  # ties within rounding: the earlier eigenspace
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


def unify(
    spaces: list[Eigenspace], X: np.ndarray, limits: Thresholds, groups: np.ndarray | None = None
) -> list[Eigenspace]:
    """Final selection and unification (3.3.3): discard order-0 eigenspaces, then give every posture to one
    eigenspace at most; as after the datapoint reduction, an eigenspace that lost postures is lowered in
    dimension where the thresholds allow.

    Without ``groups`` each posture goes to the eigenspace (among those holding it) that reconstructs it
    best, the paper's reading. With ``groups`` (the movement of each posture) a movement goes to one
    eigenspace as a whole: :func:`movement_members` chooses it, and the movement's postures within delta_th
    of it become its members (the rest belong to none)."""
    spaces = [s for s in spaces if s.dimension > 0]
    if not spaces:
        return spaces
    owner, point, error = member_errors(spaces, X)
    if groups is None:
        assigned = best_owner_members(len(spaces), owner, point, error, limits.tie)
    else:
        assigned = movement_members(spaces, X, limits, groups, owner, point)
    out = []
    for space, members in zip(spaces, assigned, strict=True):
        if len(members) <= space.dimension:  # too few postures left to span its directions
            continue
        changed = not np.array_equal(members, space.members)
        space.members = members
        space = lower_dimension(space, X, limits) if changed else refit(space, X)
        if space.dimension > 0:
            out.append(space)
    return out


def best_owner_members(
    n_spaces: int, owner: np.ndarray, point: np.ndarray, error: np.ndarray, tie: float
) -> list[np.ndarray]:
    """Each posture to the eigenspace (among those holding it) that reconstructs it best; deltas within
    ``tie`` of the best are tied, and of those the earlier eigenspace takes it."""
    least = np.full(point.max() + 1, np.inf)
    np.minimum.at(least, point, error)
    near = error <= least[point] + tie
    order = np.lexsort((owner, point))  # by posture, then eigenspace
    order = order[near[order]]
    first = order[np.r_[True, point[order][1:] != point[order][:-1]]]
    return [np.sort(point[first][owner[first] == j]) for j in range(n_spaces)]


def movement_members(
    spaces: list[Eigenspace],
    X: np.ndarray,
    limits: Thresholds,
    groups: np.ndarray,
    owner: np.ndarray,
    point: np.ndarray,
) -> list[np.ndarray]:
    """Each movement's eigenspace and the postures it gives it (unification by movement).

    A movement goes to the eigenspace that holds the most of its postures after the cycles (ties: the
    smaller summed squared delta over the whole movement); of its postures, those within delta_th of that
    eigenspace are its members. The eigenspaces paper keeps eigenspaces "as we are interested in movements rather
    than just static posture classification": a movement is one grasp, and its postures belong together.
    """
    _, movement = np.unique(groups, return_inverse=True)
    n_movements, n_spaces = movement.max() + 1, len(spaces)
    votes = np.zeros((n_movements, n_spaces))
    np.add.at(votes, (movement[point], owner), 1.0)
    errors = errors_to_all(X, spaces)  # (n_samples, n_spaces)
    squared = np.zeros((n_movements, n_spaces))
    np.add.at(squared, movement, errors**2)
    most = votes == votes.max(axis=1, keepdims=True)
    # most votes; ties: the smaller summed error, and sums within rounding of it: the earlier eigenspace
    contest = np.where(most, squared, np.inf)
    least = contest.min(axis=1, keepdims=True)
    chosen = np.argmax(contest <= least + TIE_TOLERANCE * np.maximum(least, limits.delta**2), axis=1)
    held = votes.max(axis=1) > 0
    rows = np.arange(len(X))
    target = chosen[movement]
    inside = held[movement] & (errors[rows, target] < limits.delta)
    return [np.flatnonzero(inside & (target == j)) for j in range(n_spaces)]
