"""The movement-by-movement candidate search of Multiple Eigenspaces (growing by whole movements, the
eigenspaces paper 3.1.2.1) and the refits and reduction that eigenspaces with the same members share: the
same candidates, eigenspaces and memberships as the scan over all postures and the separate computations."""

from __future__ import annotations

import numpy as np

from graspflow.taxonomy.eigenspaces import MultipleEigenspaces
from graspflow.taxonomy.growing import grow, make_seeds, movement_index, posture_blocks
from graspflow.taxonomy.movement_search import movement_candidates, movement_tree
from graspflow.taxonomy.selection import best_memberships
from graspflow.taxonomy.subspaces import Eigenspace, errors_to_all, refit, refit_all
from tests.taxonomy_reference import best_candidates
from tests.test_taxonomy import _lab_postures, _lab_spaces_after_one_cycle


def _movement_search(space, X, tree, moves, limits):
    inside = np.zeros(len(X), dtype=bool)
    inside[space.members] = True
    held = np.unique(moves.of[space.members])
    own = np.zeros(moves.count, dtype=bool)
    own[held] = True
    t = tree
    return movement_candidates(
        inside, own, held, len(held), t.order, t.slot, t.means, t.axes, t.start, t.points, t.rows, t.along, t.off,
        t.longest, t.centre, t.radius, t.child, t.first, t.stop, space.mean, space.basis, limits.delta,
        space.size, limits.squared_tie,
    )  # fmt: skip


def test_movement_tree_holds_every_posture_once_with_its_place_on_its_movement_line():
    X, movements = _lab_postures()
    moves = movement_index(movements)
    tree = movement_tree(X, moves, leaf_size=4)
    assert sorted(tree.rows) == list(range(len(X)))
    np.testing.assert_array_equal(tree.points, X[tree.rows])
    np.testing.assert_array_equal(tree.order[tree.slot], np.arange(moves.count))
    for j, m in enumerate(tree.order):
        at = slice(tree.start[j], tree.start[j + 1])
        assert set(tree.rows[at]) == set(np.flatnonzero(movements == np.unique(movements)[m]))
        rebuilt = tree.means[j] + np.outer(tree.along[at], tree.axes[j])
        np.testing.assert_allclose(np.linalg.norm(tree.points[at] - rebuilt, axis=1), tree.off[at], atol=1e-12)
    for node in range(len(tree.child)):
        means = tree.means[tree.first[node] : tree.stop[node]]
        assert np.linalg.norm(means - tree.centre[node], axis=1).max() <= tree.radius[node] + 1e-12


def test_movement_search_gives_the_candidates_of_the_full_scan():
    """For eigenspaces of every size and order, on the lab's postures and on the same postures quantised
    to 2 degrees (many tied deltas), the movement search returns exactly what :func:`best_candidates`
    picks from the errors of all postures under the whole-movement rule."""
    X, movements, spaces, limits = _lab_spaces_after_one_cycle()
    moves = movement_index(movements)
    checked = 0
    for data in (X, np.round(X / np.deg2rad(2.0)) * np.deg2rad(2.0)):
        tree = movement_tree(data, moves)
        for s in spaces:
            s = refit(Eigenspace(members=s.members, dimension=s.dimension), data)
            full = best_candidates(s, errors_to_all(data, [s])[:, 0], limits, movements)
            np.testing.assert_array_equal(_movement_search(s, data, tree, moves, limits), full)
            checked += len(full)
    assert checked > 500


def test_growing_by_movement_search_ends_where_the_block_search_ends():
    """:func:`grow` with the movement tree and without it: the same members, held postures, sums and
    outcomes, for seeds and for the eigenspaces of a first cycle after a reduction took some postures."""
    X, movements, spaces, limits = _lab_spaces_after_one_cycle()
    moves, blocks = movement_index(movements), posture_blocks(X)
    tree = movement_tree(X, moves)
    seeds = [refit(s, X) for s in make_seeds(movements, 4)][::7]
    for s in spaces[::2]:
        s.members = s.members[np.arange(s.size) % 3 != 0]
    for start in seeds + [refit(s, X) for s in spaces[::2]]:
        a = refit(Eigenspace(members=start.members.copy(), dimension=start.dimension), X)
        b = refit(Eigenspace(members=start.members.copy(), dimension=start.dimension), X)
        assert grow(a, X, blocks, limits, None, moves, True) == grow(b, X, blocks, limits, None, moves, True, tree)
        np.testing.assert_array_equal(a.members, b.members)
        np.testing.assert_array_equal(a.held, b.held)
        np.testing.assert_array_equal(a.scatter, b.scatter)
        assert a.dimension == b.dimension and a.rho == b.rho


def test_twins_share_one_refit_and_their_reduction_is_that_of_separate_eigenspaces():
    X, movements = _lab_postures()
    limits, blocks = MultipleEigenspaces().thresholds(X), posture_blocks(X)
    grown = [refit(s, X) for s in make_seeds(movements, 4)][::3]
    for s in grown:
        grow(s, X, blocks, limits, None, movement_index(movements), True)
    separate = [refit(Eigenspace(members=s.members.copy(), dimension=s.dimension), X) for s in grown]
    refit_all(grown, X)
    assert len({id(s.mean) for s in grown}) < len(grown) / 2  # most seeds grew into an eigenspace grown before
    for a, b in zip(grown, separate, strict=True):
        np.testing.assert_array_equal(a.mean, b.mean)
        np.testing.assert_array_equal(a.basis, b.basis)
        assert a.dimension == b.dimension and a.rho == b.rho
    for threads in (1, 2):
        shared = best_memberships(grown, X, 2, threads, limits.tie)
        alone = best_memberships(separate, X, 2, threads, limits.tie)
        for a, b in zip(shared, alone, strict=True):
            np.testing.assert_array_equal(a, b)
