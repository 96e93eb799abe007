"""graspflow's estimators keep scikit-learn's contract: its own checks, parameter validation, warnings at
the iteration limit, and user-data problems as one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.estimator_checks import parametrize_with_checks

from graspflow.decompose.nmfsc import SparseNMF
from graspflow.errors import GraspflowError
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.lab.postures import closing_postures
from graspflow.taxonomy.eigenspaces import MultipleEigenspaces

# check_clustering asks for Gaussian blobs to come back as clusters. Multiple Eigenspaces models
# movements as linear spaces of dimension >= 1 and drops the order-0 eigenspaces (the eigenspaces paper, 3.3.3),
# so isotropic blobs are left in no eigenspace (label -1): the method does not claim to find them.
SKIPPED = {
    "MultipleEigenspaces": {
        "check_clustering": "blobs are order-0 eigenspaces, which the eigenspaces paper 3.3.3 discards (label -1)",
    }
}


def _expected_failures(estimator):
    return SKIPPED.get(type(estimator).__name__, {})


# Encodings left free, so that fit_transform's encodings are the least-squares ones transform finds.
CHECKED = [
    SparseNMF(2, sparseness_components=0.3, sparseness_encodings=None, max_iter=100, tol=1e-4),
    MultipleEigenspaces(),
]


@parametrize_with_checks(
    CHECKED,
    expected_failed_checks=_expected_failures,
)
def test_scikit_learn_checks(estimator, check):
    check(estimator)


def test_invalid_parameters_are_rejected_by_name():
    X = np.abs(np.random.default_rng(0).normal(size=(20, 4)))
    with pytest.raises(ValueError, match="'sparseness_components' parameter of SparseNMF must be"):
        SparseNMF(sparseness_components=1.5).fit(X)
    with pytest.raises(ValueError, match="'sigma_norm' parameter of MultipleEigenspaces must be"):
        MultipleEigenspaces(sigma_norm="trace").fit(X)
    with pytest.raises(ValueError, match="Negative values in data passed to SparseNMF"):
        SparseNMF().fit(X - 1.0)


def test_the_iteration_limit_warns():
    rng = np.random.default_rng(1)
    X = np.abs(rng.normal(size=(40, 6)))
    with pytest.warns(ConvergenceWarning, match="max_iter=2"):
        SparseNMF(n_components=3, max_iter=2, sparseness_components=0.5).fit(X)
    postures = closing_postures(20, rng)  # the first cycle always grows: one cycle is too few
    with pytest.warns(ConvergenceWarning, match="max_cycles=1"):
        MultipleEigenspaces(max_cycles=1).fit(postures[list(INNER_HAND_JOINTS)], groups=postures["movement"])


def test_postures_without_spread_are_a_user_error():
    with pytest.raises(GraspflowError, match="sigma is zero, the postures do not vary"):
        MultipleEigenspaces().fit(np.ones((30, 5)))


def test_the_seed_sets_the_start_of_nmf_sc():
    X = np.abs(np.random.default_rng(2).normal(size=(30, 8)))
    fit = lambda seed: SparseNMF(3, sparseness_components=0.5, max_iter=3, tol=0, random_state=seed).fit(X)  # noqa: E731
    assert np.array_equal(fit(4).components_, fit(4).components_)
    assert not np.allclose(fit(4).components_, fit(5).components_)
