"""The candidates of an eigenspace that grows by whole movements (the eigenspaces paper, 3.1.2.1, with
``growth: movements``), searched movement by movement.

An eigenspace takes a posture of a movement it holds none of only where it explains that whole movement
(every posture of it under delta_th). delta (Eq. 1) is the distance to an affine subspace, a convex
function of the posture, so a movement's mean posture lies no farther from the eigenspace than its
farthest posture (Jensen's inequality): a movement whose mean lies at delta_th or beyond cannot be
explained, and none of its postures is a candidate. A tree over the movements' means rules out a node
of movements with one delta (delta is 1-Lipschitz), and the postures of the movements the eigenspace
holds are read directly. A search over the postures themselves reads every posture under delta_th of
the eigenspace, most of them of movements it cannot take: in 24 joints a block of postures is as wide as
a grasp's noise, so the blocks' bounds rule out few of them.

The candidates are the same as those of the search over posture blocks and of a scan over all postures
(tests): the ``count`` smallest squared deltas under delta_th, ties at the last place broken by row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from graspflow.taxonomy.subspaces import _squared_delta

# Extra places in the candidate heap: the postures just past the ``count``-th smallest delta, so that those
# tied with it are seen without a second search.
_TIE_SLACK = 4

# Round-off allowance on a bound (in the data's units): a bound this close to a threshold rules nothing out.
_ROUND_OFF = 1e-9


@dataclass(frozen=True)
class Movements:
    """Which movement each posture belongs to, for growing that keeps to whole movements:
    ``of[i]`` is posture i's movement, ``rows[start[m]:start[m + 1]]`` the postures of movement m."""

    of: np.ndarray
    rows: np.ndarray
    start: np.ndarray

    @property
    def count(self) -> int:
        return len(self.start) - 1


def movement_index(groups: np.ndarray) -> Movements:
    """:class:`Movements` of the movement labels ``groups`` (one per posture, any hashable values)."""
    _, of = np.unique(groups, return_inverse=True)
    of = of.astype(np.int64).ravel()
    rows = np.argsort(of, kind="stable").astype(np.int64)
    start = np.r_[0, np.cumsum(np.bincount(of))].astype(np.int64)
    return Movements(of, rows, start)


@dataclass(frozen=True)
class MovementTree:
    """A binary tree over the movements' mean postures, with everything the search reads of a movement
    stored in the tree's order. Slot j holds movement ``order[j]`` (``slot`` inverts it): its mean posture
    ``means[j]``, its principal direction ``axes[j]``, and its postures ``points[start[j]:start[j + 1]]``
    (rows ``rows[...]`` of the data), the two ends of its line ``means[j] + t axes[j]`` first (those most
    likely to lie beyond delta_th of an eigenspace); posture k lies at t = ``along[k]`` on that line and
    ``off[k]`` away from it. Node n covers the slots ``first[n]:stop[n]``, whose means lie within
    ``radius[n]`` of ``centre[n]``; ``child[n]`` are its two children (-1 for a leaf)."""

    order: np.ndarray
    slot: np.ndarray
    means: np.ndarray
    axes: np.ndarray
    start: np.ndarray
    points: np.ndarray
    rows: np.ndarray
    along: np.ndarray
    off: np.ndarray
    longest: int
    centre: np.ndarray
    radius: np.ndarray
    child: np.ndarray
    first: np.ndarray
    stop: np.ndarray


def movement_tree(X: np.ndarray, moves: Movements, leaf_size: int = 8) -> MovementTree:
    """Split the movements' means at the median along their principal direction until a node holds at most
    ``leaf_size`` movements."""
    sizes = np.diff(moves.start)
    means = np.add.reduceat(X[moves.rows], moves.start[:-1], axis=0) / sizes[:, None]
    centre, radius, child, first, stop, order = [], [], [], [], [], []

    def build(ids: np.ndarray) -> int:
        k = len(centre)
        c = means[ids].mean(axis=0)
        centre.append(c)
        radius.append(np.sqrt(((means[ids] - c) ** 2).sum(axis=1)).max())
        child.append([-1, -1])
        first.append(len(order))
        stop.append(-1)
        if len(ids) <= leaf_size:
            order.extend(ids.tolist())
        else:
            spread = means[ids] - c
            direction = np.linalg.eigh(spread.T @ spread)[1][:, -1]
            ids = ids[np.argsort(spread @ direction, kind="stable")]
            half = len(ids) // 2
            child[k] = [build(ids[:half]), build(ids[half:])]
        stop[k] = len(order)
        return k

    build(np.arange(moves.count, dtype=np.int64))
    order = np.array(order, dtype=np.int64)
    start = np.r_[0, np.cumsum(sizes[order])].astype(np.int64)
    axes = np.zeros_like(means)
    rows = np.empty(len(X), dtype=np.int64)
    along, off = np.zeros(len(X)), np.zeros(len(X))
    for j, m in enumerate(order):
        own = moves.rows[moves.start[m] : moves.start[m + 1]]
        part = X[own] - means[m]
        axes[j] = np.linalg.eigh(part.T @ part)[1][:, -1]
        t = part @ axes[j]
        ends = list(dict.fromkeys([int(np.argmax(t)), int(np.argmin(t))]))
        arranged = ends + [k for k in range(len(t)) if k not in ends]
        at = slice(start[j], start[j + 1])
        rows[at] = own[arranged]
        along[at] = t[arranged]
        off[at] = np.sqrt(((part - np.outer(t, axes[j])) ** 2).sum(axis=1))[arranged]
    slot = np.empty_like(order)
    slot[order] = np.arange(len(order))
    return MovementTree(
        order=order,
        slot=slot,
        means=np.ascontiguousarray(means[order]),
        axes=axes,
        start=start,
        points=np.ascontiguousarray(X[rows]),
        rows=rows,
        along=along,
        off=off,
        longest=int(sizes.max()),
        centre=np.stack(centre),
        radius=np.array(radius),
        child=np.array(child, dtype=np.int64),
        first=np.array(first, dtype=np.int64),
        stop=np.array(stop, dtype=np.int64),
    )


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


@njit(cache=True, nogil=True)
def _line_terms(centre, axis, mean, basis, centred):
    """(a, b, c, scale) such that delta^2 (Eq. 1, as :func:`_squared_delta` computes it) at ``centre + t axis``
    is a + 2 b t + c t^2; ``scale`` bounds the size of the terms, for the rounding allowance."""
    a, b, c = 0.0, 0.0, 0.0
    for f in range(len(centre)):
        centred[f] = centre[f] - mean[f]
        a += centred[f] * centred[f]
        b += centred[f] * axis[f]
        c += axis[f] * axis[f]
    scale = a + 1.0
    for k in range(basis.shape[0]):
        b_v, b_u = 0.0, 0.0
        for f in range(len(centre)):
            b_v += basis[k, f] * centred[f]
            b_u += basis[k, f] * axis[f]
        a -= b_v * b_v
        b -= b_v * b_u
        c -= b_u * b_u
    return a, b, c, scale


@njit(cache=True, nogil=True)
def _squared_range(a, b, c, scale, t, off):
    """Bounds on the squared delta of a posture at ``t`` on a movement's line and ``off`` away from it:
    the line's delta (:func:`_line_terms`) plus or minus ``off`` (the projection off an eigenspace shortens
    no vector), widened by far more than the rounding of either computation."""
    on_line = a + 2.0 * b * t + c * t * t
    slack = 1e-12 * (scale + t * t + off * off) * 4.0
    low = max(np.sqrt(max(on_line - slack, 0.0)) - off, 0.0)
    high = np.sqrt(max(on_line + slack, 0.0)) + off
    return low * low - slack, high * high + slack


@njit(cache=True, nogil=True)
def _full_and_past(heap_squared, n, low):
    """Whether the heap is full and a posture whose squared delta is at least ``low`` could not enter it."""
    return n == len(heap_squared) and low >= heap_squared[0]


@njit(cache=True, nogil=True)
def _movement_heap(
    inside, own, own_list, n_own, order, slot, means, axes, start, points, rows, along, off, longest,
    centre, radius, child, first, stop, mean, basis, threshold, capacity,
):  # fmt: skip
    """The ``capacity`` smallest (squared delta, row) under ``threshold`` among the candidates, in a heap:
    the non-members (``inside`` by row) of the movements the eigenspace holds (``own_list[:n_own]``), and
    every posture of the other movements it explains whole.

    A posture's delta is known within ``off`` of its movement line's (:func:`_squared_range`, a few
    operations from the line's three terms), so a posture is computed only where that range leaves open
    whether it lies under delta_th or enters the heap. The tree gives the movements whose mean lies under
    delta_th; they are read in the order of their postures' lowest bound, until the heap is full and the
    bound passes its largest entry."""
    centred = np.empty(points.shape[1])
    heap_squared = np.empty(capacity)
    heap_row = np.empty(capacity, dtype=np.int64)
    squares = np.empty(longest)
    n, limit = 0, threshold * threshold
    for i in range(n_own):
        j = slot[own_list[i]]
        outside = False
        for k in range(start[j], start[j + 1]):
            if not inside[rows[k]]:
                outside = True
                break
        if not outside:
            continue
        a, b, c, scale = _line_terms(means[j], axes[j], mean, basis, centred)
        for k in range(start[j], start[j + 1]):
            if inside[rows[k]]:
                continue
            low, _ = _squared_range(a, b, c, scale, along[k], off[k])
            if low >= limit or _full_and_past(heap_squared, n, low):
                continue
            squared = _squared_delta(points[k], mean, basis, centred)
            if squared < limit and (n < capacity or squared < heap_squared[0]):
                n = _offer(heap_squared, heap_row, n, squared, rows[k])
    near = np.empty(len(means), dtype=np.int64)
    near_low = np.empty(len(means))
    terms = np.empty((len(means), 4))
    n_near = 0
    stack = np.empty(len(child), dtype=np.int64)
    stack_delta = np.empty(len(child))
    stack[0], stack_delta[0], depth = 0, np.sqrt(_squared_delta(centre[0], mean, basis, centred)), 1
    while depth:
        depth -= 1
        node, at = stack[depth], stack_delta[depth]
        if at - radius[node] - _ROUND_OFF >= threshold:  # no movement mean under delta_th
            continue
        if child[node, 0] >= 0:
            for c_node in (child[node, 0], child[node, 1]):
                stack[depth] = c_node
                stack_delta[depth] = np.sqrt(_squared_delta(centre[c_node], mean, basis, centred))
                depth += 1
            continue
        for j in range(first[node], stop[node]):
            if own[order[j]]:
                continue
            a, b, c, scale = _line_terms(means[j], axes[j], mean, basis, centred)
            if a - 1e-12 * scale * 4.0 >= limit:  # Jensen: some posture of the movement is at delta_th or beyond
                continue
            lowest, unexplained = np.inf, False
            for k in range(start[j], start[j + 1]):
                low, _ = _squared_range(a, b, c, scale, along[k], off[k])
                lowest = min(lowest, low)
                if low >= limit:
                    unexplained = True
                    break
            if unexplained:
                continue
            near[n_near], near_low[n_near] = j, lowest
            terms[n_near, 0], terms[n_near, 1], terms[n_near, 2], terms[n_near, 3] = a, b, c, scale
            n_near += 1
    for i in np.argsort(near_low[:n_near]):
        if _full_and_past(heap_squared, n, near_low[i]):
            break
        j, a, b, c, scale = near[i], terms[i, 0], terms[i, 1], terms[i, 2], terms[i, 3]
        explained = True
        for k in range(start[j], start[j + 1]):
            low, high = _squared_range(a, b, c, scale, along[k], off[k])
            squares[k - start[j]] = -1.0  # not computed: under delta_th for sure
            if high >= limit:
                squares[k - start[j]] = _squared_delta(points[k], mean, basis, centred)
                if squares[k - start[j]] >= limit:
                    explained = False
                    break
        if not explained:
            continue
        for k in range(start[j], start[j + 1]):
            low, _ = _squared_range(a, b, c, scale, along[k], off[k])
            if _full_and_past(heap_squared, n, low):
                continue
            squared = squares[k - start[j]]
            if squared < 0.0:
                squared = _squared_delta(points[k], mean, basis, centred)
            if n < capacity or squared < heap_squared[0]:
                n = _offer(heap_squared, heap_row, n, squared, rows[k])
    return heap_squared[:n], heap_row[:n]


@njit(cache=True, nogil=True)
def movement_candidates(
    inside, own, own_list, n_own, order, slot, means, axes, start, points, rows, along, off, longest,
    centre, radius, child, first, stop, mean, basis, threshold, count, tie,
):  # fmt: skip
    """The ``count`` candidates of smallest delta under ``threshold``, in row order (see
    :func:`_movement_heap`). Squared deltas within ``tie`` of the ``count``-th smallest are one value: of
    the postures tied there, the lowest rows enter. When the tie runs past the heap, the search is repeated
    with a larger one until it holds all of the tie."""
    slack = _TIE_SLACK
    while True:
        values, found = _movement_heap(
            inside, own, own_list, n_own, order, slot, means, axes, start, points, rows, along, off, longest,
            centre, radius, child, first, stop, mean, basis, threshold, count + slack,
        )  # fmt: skip
        n = len(values)
        if n <= count:
            return np.sort(found)
        by_value = np.argsort(values)
        values, found = values[by_value], found[by_value]
        last = values[count - 1]
        tied = np.abs(values - last) <= tie
        if n < count + slack or not tied[-1]:
            sure = found[:count][~tied[:count]]
            band = np.sort(found[tied])
            return np.sort(np.concatenate((sure, band[: count - len(sure)])))
        slack *= 4
