"""Growing eigenspaces (the eigenspaces paper, 3.1.1 and 3.1.2.1): seeds of adjacent postures, then each eigenspace
takes the non-members it reconstructs best while its error allows, raising its dimension when it must.

The candidate search reads the postures in compact blocks in best-first order, or, when growing keeps to
whole movements, movement by movement (:mod:`~graspflow.taxonomy.movement_search`; the same candidates);
one compiled call grows an eigenspace until it stops and releases the GIL, so eigenspaces grow in
parallel threads.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import dataclass

import numpy as np
from numba import njit

from graspflow.taxonomy.movement_search import (
    _TIE_SLACK,
    Movements,
    MovementTree,
    _offer,
    movement_candidates,
    movement_index,
)
from graspflow.taxonomy.subspaces import Eigenspace, Thresholds, _squared_delta, rho_by_dimension

__all__ = ["MovementTree", "Movements", "grow", "make_seeds", "movement_index", "posture_blocks"]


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


@njit(cache=True, nogil=True)
def _explains_movement(X, m, move_rows, move_start, mean, basis, limit, centred):
    """Every posture of movement ``m`` has delta^2 under ``limit`` (the eigenspace explains the movement)."""
    for k in range(move_start[m], move_start[m + 1]):
        if _squared_delta(X[move_rows[k]], mean, basis, centred) >= limit:
            return False
    return True


@njit(cache=True, nogil=True)
def _foreign_and_unexplained(
    row, X, move_of, move_rows, move_start, own, verdict, touched, n_touched, mean, basis, limit, centred
):
    """Whether posture ``row`` belongs to a movement the eigenspace does not hold (``own``) and does not
    explain as a whole; ``verdict`` caches the answer per movement (0 unknown, 1 explained, 2 not) and
    ``touched[:n_touched[0]]`` lists the movements it was asked about, for the caller to clear."""
    m = move_of[row]
    if own[m]:
        return False
    if verdict[m] == 0:
        verdict[m] = 1 if _explains_movement(X, m, move_rows, move_start, mean, basis, limit, centred) else 2
        touched[n_touched[0]] = m
        n_touched[0] += 1
    return verdict[m] == 2


@njit(cache=True, nogil=True)
def _block_candidates(
    points,
    order,
    start,
    centres,
    radii,
    skip,
    mean,
    basis,
    threshold,
    count,
    tie,
    X,
    move_of,
    move_rows,
    move_start,
    own,
    verdict,
    touched,
):
    """The ``count`` rows with the smallest delta below ``threshold``, in index order, among the postures
    not marked in ``skip``, by a best-first search over the blocks. delta is 1-Lipschitz in the posture,
    so no posture of a block whose centre lies at delta_c from the space is closer than delta_c - radius:
    blocks are read in the order of that bound, until it reaches the threshold or the largest delta kept.
    ``points`` are the postures in block order (``points[i]`` is row ``order[i]``), and ``skip`` is indexed
    the same way, so that a block is read from contiguous memory.

    Postures belong to movements (``move_of``; movement m's postures are ``move_rows[move_start[m]:
    move_start[m + 1]]``), and ``own`` marks those the eigenspace holds: a posture of another movement is
    a candidate only if every posture of its movement is under ``threshold``, so that an eigenspace
    crosses into another movement only where it explains that whole movement. ``verdict`` and ``touched``
    are scratch (one entry per movement, left cleared).

    Squared deltas within ``tie`` of the ``count``-th smallest are one value: of the postures tied there,
    the lowest rows enter, so that which of two equally near postures (a glove's quantised readings, a held
    posture recorded twice) enters does not hang on rounding."""
    n_touched = np.zeros(1, dtype=np.int64)
    chosen = _block_candidates_within(
        points, order, start, centres, radii, skip, mean, basis, threshold, count, tie,
        X, move_of, move_rows, move_start, own, verdict,
        touched, n_touched,
    )  # fmt: skip
    for k in range(n_touched[0]):
        verdict[touched[k]] = 0
    return chosen


@njit(cache=True, nogil=True)
def _block_candidates_within(
    points, order, start, centres, radii, skip, mean, basis, threshold, count, tie,
    X, move_of, move_rows, move_start, own, verdict, touched,
    n_touched,
):  # fmt: skip
    centred = np.empty(points.shape[1])
    bounds = np.empty(len(radii))
    for b in range(len(radii)):
        bounds[b] = np.sqrt(_squared_delta(centres[b], mean, basis, centred)) - radii[b] - 1e-9  # round-off
    near = np.flatnonzero(bounds < threshold)
    near = near[np.argsort(bounds[near])]
    capacity = count + _TIE_SLACK
    heap_squared = np.empty(capacity)  # squared deltas: the same order, no root per posture
    heap_row = np.empty(capacity, dtype=np.int64)
    n, limit = 0, threshold * threshold
    for b in near:
        if n == capacity and bounds[b] >= np.sqrt(heap_squared[0]):
            break
        for position in range(start[b], start[b + 1]):
            if skip[position]:
                continue
            squared = _squared_delta(points[position], mean, basis, centred)
            if squared < limit and (n < capacity or squared < heap_squared[0]):
                row = order[position]
                if _foreign_and_unexplained(
                    row,
                    X,
                    move_of,
                    move_rows,
                    move_start,
                    own,
                    verdict,
                    touched,
                    n_touched,
                    mean,
                    basis,
                    limit,
                    centred,
                ):
                    continue
                n = _offer(heap_squared, heap_row, n, squared, row)
    if n <= count:
        return np.sort(heap_row[:n])
    by_value = np.argsort(heap_squared[:n])
    values, rows = heap_squared[:n][by_value], heap_row[:n][by_value]
    last = values[count - 1]
    tied = np.abs(values - last) <= tie
    if n == capacity and tied[-1]:  # the tie runs past the heap: gather all of it
        return _tied_candidates(
            points, order, start, bounds, near, skip, mean, basis, limit, count, tie, last,
            X, move_of, move_rows, move_start, own, verdict,
            touched, n_touched,
        )  # fmt: skip
    sure = rows[:count][~tied[:count]]
    band = np.sort(rows[tied])
    return np.sort(np.concatenate((sure, band[: count - len(sure)])))


@njit(cache=True, nogil=True)
def _tied_candidates(
    points, order, start, bounds, near, skip, mean, basis, limit, count, tie, last,
    X, move_of, move_rows, move_start, own, verdict, touched,
    n_touched,
):  # fmt: skip
    """The candidates of :func:`_block_candidates` when more postures tie at the ``count``-th smallest
    squared delta ``last`` than its heap holds: a second pass over the blocks near enough."""
    centred = np.empty(points.shape[1])
    reach = np.sqrt(last + tie)
    sure, band = [], []
    for b in near:
        if bounds[b] >= reach:
            break
        for position in range(start[b], start[b + 1]):
            if skip[position]:
                continue
            squared = _squared_delta(points[position], mean, basis, centred)
            if squared >= limit or squared > last + tie:
                continue
            row = order[position]
            if _foreign_and_unexplained(
                row, X, move_of, move_rows, move_start, own, verdict, touched, n_touched, mean, basis, limit, centred
            ):
                continue
            if squared < last - tie:
                sure.append(row)
            else:
                band.append(row)
    chosen = np.array(sure, dtype=np.int64)
    tied = np.sort(np.array(band, dtype=np.int64))
    return np.sort(np.concatenate((chosen, tied[: count - len(chosen)])))


_ACCEPTED, _UPGRADED, _REVERTED = 0, 1, 2


@njit(cache=True)
def _grown(X, rows, count, total, scatter, dimension, rho_upgrade, rho_accept, max_dimension):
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
        if dimension + 1 <= min(n - 1, n_features, max_dimension) and rho[dimension + 1] < rho_accept:
            code, d = _UPGRADED, dimension + 1
        else:
            return _REVERTED, total, scatter, dimension, 0.0, mean, empty
    basis = np.empty((d, n_features))
    for k in range(d):
        basis[k] = vectors[:, n_features - 1 - k]
    return code, total, scatter, d, rho[d], mean, basis


@njit(cache=True)
def _wider(count, total, scatter, dimension):
    """The first ``dimension + 1`` principal directions of a space's ``count`` members (from their sums) and
    the rho (Eq. 2) they leave."""
    mean = total / count
    values, vectors = np.linalg.eigh(scatter / count - np.outer(mean, mean))  # ascending
    n_features = len(total)
    basis = np.empty((dimension + 1, n_features))
    for k in range(dimension + 1):
        basis[k] = vectors[:, n_features - 1 - k]
    return basis, rho_by_dimension(values)[dimension + 1]


OUTCOMES = ("accepted", "upgraded", "reverted", "exhausted", "accepted again", "upgraded again")


_EXHAUSTED, _AGAIN = 3, 4  # outcome codes after _ACCEPTED, _UPGRADED, _REVERTED; "again" = code + _AGAIN


def grow(
    space: Eigenspace,
    X: np.ndarray,
    blocks: PostureBlocks,
    limits: Thresholds,
    max_steps: int | None = None,
    movements: Movements | None = None,
    upgrade_exhausted: bool = False,
    tree: MovementTree | None = None,
) -> dict[str, int]:
    """Grow one eigenspace until it stops (3.1.2.1), or for at most ``max_steps`` iterations: each takes the
    at most ``size`` non-members of smallest delta under delta_th (a best-first search over the blocks) and
    applies the accept / upgrade / revert test of :func:`_grown`, all in compiled code. With ``movements``,
    a posture of a movement the eigenspace holds none of is a candidate only if the eigenspace explains
    that whole movement (every posture of it under delta_th); without, any posture is (the paper's reading).
    With ``tree`` (:func:`~graspflow.taxonomy.movement_search.movement_tree` of ``movements``) the candidates
    are searched movement by movement instead of in the blocks; they are the same.
    A space grows independently of the others, so spaces can grow in parallel threads (the kernel releases
    the GIL). Returns how many iterations ended with each of :data:`OUTCOMES`."""
    moves = movements if movements is not None else _one_movement(len(X))
    if tree is not None and movements is None:
        raise ValueError("grow: a movement tree needs the movements it was built from")
    if len(getattr(_scratch, "inside", ())) != len(X) or len(_scratch.own) != moves.count:
        _scratch.inside, _scratch.seen = np.zeros(len(X), dtype=np.bool_), np.zeros(len(X), dtype=np.bool_)
        _scratch.own, _scratch.verdict = np.zeros(moves.count, dtype=np.bool_), np.zeros(moves.count, dtype=np.int8)
        _scratch.touched = np.zeros(moves.count, dtype=np.int64)
        _scratch.own_list = np.zeros(moves.count, dtype=np.int64)
        _scratch.identity = np.arange(len(X), dtype=np.int64)
    inside, seen = _scratch.inside, _scratch.seen
    # the movement search reads the membership mask by row, the block search by position in block order
    position = blocks.position if tree is None else _scratch.identity
    t = _NO_TREE if tree is None else tree
    held = space.members if space.held is None else space.held
    members, held, total, scatter, dimension, rho, mean, basis, counts, stopped = _grow_until_stopped(
        X, blocks.points, blocks.order, position, blocks.start, blocks.centres, blocks.radii, inside, seen,
        space.members, held, space.total, space.scatter, space.dimension, space.rho, space.mean, space.basis,
        limits.delta, limits.squared_tie, limits.rho_upgrade, limits.rho_accept, limits.max_dimension,
        2**62 if max_steps is None else max_steps, moves.of, moves.rows, moves.start, _scratch.own, _scratch.verdict,
        _scratch.touched, upgrade_exhausted, tree is not None, _scratch.own_list,
        t.order, t.slot, t.means, t.axes, t.start, t.points, t.rows, t.along, t.off, t.longest,
        t.centre, t.radius, t.child, t.first, t.stop,
    )  # fmt: skip
    space.members, space.held, space.total, space.scatter = members, held, total, scatter
    space.dimension, space.rho, space.mean, space.basis = int(dimension), float(rho), mean, basis
    space.growing = not stopped
    return dict(zip(OUTCOMES, counts.tolist(), strict=True))


_scratch = threading.local()  # per thread: membership masks that the growing kernel leaves cleared

_NO_TREE = MovementTree(
    order=np.zeros(1, dtype=np.int64), slot=np.zeros(1, dtype=np.int64), means=np.zeros((1, 1)),
    axes=np.zeros((1, 1)), start=np.zeros(2, dtype=np.int64), points=np.zeros((1, 1)),
    rows=np.zeros(1, dtype=np.int64), along=np.zeros(1), off=np.zeros(1), longest=1, centre=np.zeros((1, 1)),
    radius=np.zeros(1), child=np.full((1, 2), -1, dtype=np.int64), first=np.zeros(1, dtype=np.int64),
    stop=np.zeros(1, dtype=np.int64),
)  # fmt: skip


def _one_movement(n: int) -> Movements:
    """All ``n`` postures as one movement: every eigenspace holds it, so growing is not restricted."""
    return Movements(np.zeros(n, dtype=np.int64), np.arange(n, dtype=np.int64), np.array([0, n], dtype=np.int64))


@njit(cache=True, nogil=True)
def _hold_movements(rows, move_of, own, own_list, n_own):
    """Mark the movements of ``rows`` as held, listing the new ones in ``own_list``; returns the new count."""
    for row in rows:
        m = move_of[row]
        if not own[m]:
            own[m] = True
            own_list[n_own] = m
            n_own += 1
    return n_own


@njit(cache=True, nogil=True)
def _candidates(
    by_movement, X, points, order, start, centres, radii, inside, own, own_list, n_own, verdict, touched,
    move_of, move_rows, move_start, tree_order, slot, means, axes, tree_start, tree_points, tree_rows, along, off,
    longest, node_centre, node_radius, child, first, stop, mean, basis, delta_th, size, tie,
):  # fmt: skip
    """The candidates of one growing iteration, by the movement search or the block search (the same)."""
    if by_movement:
        return movement_candidates(
            inside, own, own_list, n_own, tree_order, slot, means, axes, tree_start, tree_points, tree_rows, along,
            off, longest, node_centre, node_radius, child, first, stop, mean, basis, delta_th, size, tie,
        )  # fmt: skip
    return _block_candidates(
        points, order, start, centres, radii, inside, mean, basis, delta_th, size, tie,
        X, move_of, move_rows, move_start, own, verdict, touched,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _grow_until_stopped(
    X, points, order, position, start, centres, radii, inside, seen, members, held, total, scatter, dimension, rho,
    mean, basis, delta_th, tie, rho_upgrade, rho_accept, max_dimension, max_steps,
    move_of, move_rows, move_start, own, verdict, touched, upgrade_exhausted, by_movement, own_list,
    tree_order, slot, means, axes, tree_start, tree_points, tree_rows, along, off, longest,
    node_centre, node_radius, child, first, stop,
):  # fmt: skip
    inside[position[members]] = True  # by the position the search reads it at
    seen[held] = True
    n_own = _hold_movements(members, move_of, own, own_list, 0)
    counts = np.zeros(6, dtype=np.int64)
    entered, novel = [members], [held]  # sorted arrays whose union is the new members / held postures
    size, stopped = len(members), False
    for _ in range(max_steps):
        chosen = _candidates(
            by_movement, X, points, order, start, centres, radii, inside, own, own_list, n_own, verdict, touched,
            move_of, move_rows, move_start, tree_order, slot, means, axes, tree_start, tree_points, tree_rows, along,
            off, longest, node_centre, node_radius, child, first, stop, mean, basis, delta_th, size, tie,
        )  # fmt: skip
        if len(chosen) == 0 and upgrade_exhausted and dimension < min(size - 1, X.shape[1] - 1, max_dimension):
            # No posture under delta_th of the eigenspace as it is: the one with a direction more (never all
            # of the data's) may reach on along its members' spread, where rho stays under rho_th1.
            wider, rho_wider = _wider(size, total, scatter, dimension)
            if rho_wider < rho_accept:
                chosen = _candidates(
                    by_movement, X, points, order, start, centres, radii, inside, own, own_list, n_own, verdict,
                    touched, move_of, move_rows, move_start, tree_order, slot, means, axes, tree_start, tree_points,
                    tree_rows, along, off, longest, node_centre, node_radius, child, first, stop, mean, wider,
                    delta_th, size, tie,
                )  # fmt: skip
                if len(chosen):
                    dimension, basis = dimension + 1, wider
        if len(chosen) == 0:
            counts[_EXHAUSTED] += 1
            stopped = True
            break
        step = _grown(X, chosen, size, total, scatter, dimension, rho_upgrade, rho_accept, max_dimension)
        if step[0] == _REVERTED:
            counts[_REVERTED] += 1
            stopped = True
            break
        code, total, scatter, dimension, rho, mean, basis = step
        first_time = np.array([not seen[row] for row in chosen])
        inside[position[chosen]] = True
        seen[chosen] = True
        n_own = _hold_movements(chosen, move_of, own, own_list, n_own)
        entered.append(chosen)
        fresh = first_time.any()
        if fresh:
            novel.append(chosen[first_time])
        counts[code if fresh else code + _AGAIN] += 1
        size += len(chosen)
    members, held = _sorted_union(entered), _sorted_union(novel)
    inside[position[members]] = False
    seen[held] = False
    own[own_list[:n_own]] = False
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
