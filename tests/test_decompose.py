"""Decompositions: PCA against numpy, Hoyer's NMF-SC, ICA ranking and limits, the kinaesthetic paper's temporal SVD,
the multimodal paper's tables."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import nnls
from sklearn.exceptions import ConvergenceWarning

from graspflow.decompose.columns import compress_columns, expand_components
from graspflow.decompose.multimodal import MODALITIES, nmse, stack_modalities, sweep
from graspflow.decompose.nmfsc import (
    SparseNMF,
    hoyer_projection,
    hoyer_projection_iterative,
    l1_for_sparseness,
    nonnegative_encodings,
    sparseness,
)
from graspflow.decompose.synergies import ica_synergies, pca_synergies, principal_angles_deg
from graspflow.decompose.temporal import active_samples, merge_demonstrations, preprocess, rmse_by_primitives
from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.lab.postures import closing_postures


# --- PCA ---------------------------------------------------------------------------------------------
def test_pca_variance_equals_an_independent_svd_of_the_centred_data():
    frame = closing_postures(60, np.random.default_rng(0))
    X = frame[list(INNER_HAND_JOINTS)].to_numpy()
    syn = pca_synergies(X, 24)
    centred = X - X.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    ratio = s**2 / np.sum(s**2)
    assert np.allclose(syn.extra["explained_variance_ratio"], ratio[: len(syn.components)], atol=1e-10, rtol=0)
    assert np.allclose(syn.extra["explained_variance"], s[: len(syn.components)] ** 2 / (len(X) - 1), rtol=1e-10)
    assert np.allclose(syn.reconstruct(), X, atol=1e-10)  # all PCs: exact
    sd = np.sqrt(syn.extra["explained_variance"])
    assert np.allclose(syn.coefficient_range, np.stack([-2 * sd, 2 * sd], axis=1))


def test_first_pcs_span_the_true_synergy_subspace():
    rng = np.random.default_rng(1)
    truth, _ = np.linalg.qr(rng.normal(size=(24, 3)))  # three synergies in joint space
    scores = rng.normal(size=(500, 3)) * [0.6, 0.4, 0.25]
    X = 0.3 + scores @ truth.T + rng.normal(0, np.deg2rad(1.0), (500, 24))
    angles = principal_angles_deg(pca_synergies(X, 3).components, truth.T)
    assert angles.max() < 3.0
    # two PCs hold the two strongest synergies, and the third one is far outside their span
    two = pca_synergies(X, 2).components
    assert principal_angles_deg(two, truth[:, :2].T).max() < 8.0  # sampling mixes synergies 2 and 3 a little
    assert principal_angles_deg(truth[:, 2:].T, two)[0] > 80.0


# --- Hoyer's projection and NMF-SC ------------------------------------------------------------------
@pytest.mark.parametrize("target", [0.0, 0.3, 0.6, 0.9, 0.99])
def test_closed_form_projection_equals_hoyers_iterative_algorithm(target):
    rng = np.random.default_rng(2)
    X = rng.normal(size=(40, 57))
    X[:10] = np.abs(X[:10])
    l2 = np.linalg.norm(X, axis=1)
    l1 = l1_for_sparseness(57, target) * l2
    ours = hoyer_projection(X, l1, l2)
    reference = np.stack([hoyer_projection_iterative(x, a, b) for x, a, b in zip(X, l1, l2, strict=True)])
    assert np.abs(ours - reference).max() < 1e-6  # the iterative one is the less exact of the two
    assert np.all(ours >= 0)
    assert np.allclose(np.linalg.norm(ours, axis=1), l2, rtol=1e-10)
    assert np.abs(sparseness(ours) - target).max() < 1e-9


def test_nmfsc_reaches_the_requested_sparseness_and_lowers_the_objective_monotonically():
    rng = np.random.default_rng(3)
    V = np.abs(rng.normal(size=(60, 3))) @ np.abs(rng.normal(size=(3, 200))) + 0.05 * np.abs(rng.normal(size=(60, 200)))
    model = SparseNMF(6, sparseness_components=0.65, sparseness_encodings=0.4, max_iter=150, tol=0.0).fit(V)
    H = model.transform(V)
    assert np.abs(sparseness(model.components_, axis=1) - 0.65).max() < 1e-6
    H_fit = model.fit_transform(V)
    assert np.abs(sparseness(H_fit, axis=0) - 0.4).max() < 1e-6
    assert np.all(np.diff(model.objective_) <= 1e-9 * model.objective_[0])
    assert model.objective_[-1] < 0.3 * model.objective_[0]
    assert np.all(H >= 0) and np.all(model.components_ >= 0)
    with pytest.raises(ValueError, match="Negative values"):
        SparseNMF(2).fit(-V)


def test_nonnegative_encodings_agree_with_scipy_nnls():
    rng = np.random.default_rng(4)
    W = np.abs(rng.normal(size=(8, 120)))
    X = np.abs(rng.normal(size=(5, 8))) @ W + 0.1 * rng.normal(size=(5, 120))
    ours = nonnegative_encodings(X, W, iterations=3000)
    for row, x in zip(ours, X, strict=True):
        reference, _ = nnls(W.T, x)
        assert np.linalg.norm(x - row @ W) == pytest.approx(np.linalg.norm(x - reference @ W), rel=1e-6)


# --- ICA ---------------------------------------------------------------------------------------------
def test_ica_ranks_by_kurtosis_and_keeps_reconstructions_inside_the_joint_limits():
    rng = np.random.default_rng(5)
    lower, upper = human_limits(INNER_HAND_JOINTS)
    sources = np.column_stack([rng.laplace(size=800), rng.uniform(-1, 1, 800), rng.exponential(size=800)])
    mixing = np.abs(rng.normal(size=(3, 24))) * 0.15
    X = np.clip((lower + upper) / 2 + sources @ mixing, lower, upper)
    syn = ica_synergies(X, 3, lower, upper)
    assert np.all(np.diff(syn.extra["kurtosis"]) <= 0)  # heaviest tails first
    for c, (low, high) in zip(syn.components, syn.coefficient_range, strict=True):
        for coefficient in (low, high):
            posture = syn.mean + coefficient * c
            assert np.all(posture >= lower - 1e-9) and np.all(posture <= upper + 1e-9)


# --- the kinaesthetic paper ------------------------------------------------------------------------------------------
def test_rmse_by_primitives_follows_eq_2():
    rng = np.random.default_rng(6)
    J = rng.normal(size=(9, 40))
    R = rmse_by_primitives(J)
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    approx = (U[:, :2] * S[:2]) @ Vt[:2]
    assert np.allclose(R[1], np.sqrt(((approx - J) ** 2).sum(axis=1) / 40))
    assert np.allclose(R[-1], 0.0, atol=1e-12)
    assert np.all(np.diff(R.sum(axis=1)) <= 1e-12)  # more primitives never hurt


def test_preprocessing_drops_the_stationary_ends_and_smooths():
    contact = np.r_[np.zeros(10), np.ones(30), np.zeros(8)]
    assert active_samples(contact) == slice(10, 40)
    joints = np.tile(np.linspace(0, 1, 48)[:, None], (1, 9)) + np.random.default_rng(7).normal(0, 0.05, (48, 9))
    J = preprocess(joints, contact)
    assert J.shape == (9, 30)
    assert np.std(np.diff(J, axis=1)) < np.std(np.diff(joints[10:40].T, axis=1))


def test_merged_policy_reproduces_demonstrations_of_one_movement():
    rng = np.random.default_rng(8)
    postures = rng.normal(size=(9, 2))
    matrices = []
    for length in (96, 110, 125, 140, 156):  # the kinaesthetic paper's range of demonstration lengths
        s = np.linspace(0, 1, length)
        modulation = np.column_stack([np.sin(np.pi * s / 2), s**2])
        matrices.append(postures @ (modulation.T * [[30.0], [10.0]]) + rng.normal(0, 0.2, (9, length)))
    policy, samples, owner = merge_demonstrations(matrices, 2, tuple(f"j{i}" for i in range(9)), clusters=7)
    assert policy.milestones_t.shape == (7, 2)  # 7 milestones per primitive (the kinaesthetic paper's K)
    assert np.all(policy.milestones_t >= 0) and np.all(policy.milestones_t <= 1)
    assert np.all(np.diff(policy.milestones_t, axis=0) > 0)
    t = np.linspace(0, 1, 156)
    assert np.sqrt(np.mean((policy.trajectory(t) - matrices[-1].T) ** 2)) < 1.5  # degrees, vs a 40 deg movement
    assert len(np.unique(owner)) == 5 and samples.shape[1] == 3


def test_temporal_table_on_the_real_icub_recordings(shared_data):
    from graspflow.io.icub import find_icub_files, read_icub_grasp

    files = [f for f in find_icub_files(shared_data / "icub_grasp" / "iCubGraspDataset") if "book" in f.name]
    assert len(files) == 20
    matrices, worst = [], []
    for path in files:
        grasp = read_icub_grasp(path)
        J = preprocess(grasp.encoders_deg, grasp.fingertip_contact.max(axis=1) > 10)
        matrices.append(J)
        worst.append(rmse_by_primitives(J).max(axis=1))
    scale = max(np.abs(J).max() for J in matrices)
    worst = np.array(worst).max(axis=0) / scale * 100
    # the kinaesthetic paper on its cuboid: at most 11.6 % with 2 primitives and 9.5 % with 3; the public recordings are
    # shorter (a few to two dozen slices after contact trimming), so the SVD has less to explain
    assert worst[1] < 11.6 and worst[2] < 9.5 and worst[0] > worst[1] > worst[2]
    policy, _, _ = merge_demonstrations(matrices, 3, tuple(range(9)), clusters=7)
    assert policy.trajectory(np.linspace(0, 1, 50)).shape == (50, 9)


# --- the multimodal paper ----------------------------------------------------------------------------------------
def _cups_like(rng, n=90):
    """A low-rank multimodal table whose modalities share hidden factors (objects split 2:1)."""
    factors = np.abs(rng.normal(size=(n, 4)))

    def block(width):
        return np.maximum(factors @ np.abs(rng.normal(size=(4, width))) + 0.01 * rng.normal(size=(n, width)), 0)

    depth, silhouette, contact = block(6 * 5), block(8 * 6), block(8 * 6)
    markers = factors @ rng.normal(size=(4, 81)) * 0.01
    onehot = np.eye(3)[rng.integers(0, 3, n)]
    frame = pd.DataFrame(
        {
            "object": [f"cup{i % 6}" for i in range(n)],
            "grasp_type": "side",
            "split": ["test" if i % 6 >= 4 else "train" for i in range(n)],
        }
    )
    for name, values in zip(MODALITIES, (depth, silhouette, contact, markers, onehot), strict=True):
        frame[name] = list(values.astype(np.float32))
    names = ["thumb_nail", "index_nail", "middle_nail", "ring_nail", "little_nail"] + [f"m{i}" for i in range(22)]
    shapes = {"depth": [6, 5], "silhouette": [8, 6], "contact": [8, 6], "marker_names": names}
    return frame, shapes


def test_multimodal_stacking_weights_and_nmse():
    frame, shapes = _cups_like(np.random.default_rng(9))
    train = (frame.split == "train").to_numpy()
    data = stack_modalities(frame, shapes, "balanced", train)
    for modality in MODALITIES:
        block = data.X[train, data.slices[modality]] - data.shift[data.slices[modality]]
        assert np.mean(np.sum(block**2, axis=1)) == pytest.approx(1.0, rel=1e-6)
    assert data.X.min() >= 0
    X = data.X
    assert nmse(X, X) == 0.0 and nmse(X, np.zeros_like(X)) == pytest.approx(1.0)


def test_multimodal_sweep_predicts_missing_modalities_from_measured_ones():
    frame, shapes = _cups_like(np.random.default_rng(10))
    data = stack_modalities(frame, shapes, "balanced", (frame.split == "train").to_numpy())
    # four dense hidden factors: sparseness 0.5 lets four sparse-encoded components hold them
    table1, table2 = sweep(
        data, ("pca", "nmf", "nmfsc", "kmeans"), (4, 8, "all"), predict_components=(4,), sparseness=0.5
    )
    t1 = table1.set_index(["method", "components"])
    assert t1.loc[("pca", "all"), "nmse_train"] < 1e-20  # as many PCs as samples: exact (Table 1's last column)
    assert t1.loc[("pca", "4"), "nmse_test"] < 0.05  # four hidden factors generalise to the held-out objects
    for method in ("nmf", "nmfsc"):
        train = t1.loc[method, "nmse_train"]
        assert train["4"] > train["8"] > train["all"]  # a larger basis grows from the smaller one
        assert train["all"] < 1e-4  # converged, as many components as samples: the samples themselves
    t2 = table2.set_index("method")
    for method, bound in (("pca", 0.1), ("nmf", 0.15), ("nmfsc", 0.15)):
        assert t2.loc[method, "nmse_all_test"] < bound  # contacts and markers predicted (zeros would give ~0.4)
        assert t2.loc[method, "nmse_measured_test"] <= t2.loc[method, "nmse_all_test"] + 0.05


def test_the_sweep_gives_the_same_tables_on_two_workers_as_in_process():
    """One job per method, each with one BLAS thread: the tables do not depend on where the jobs ran."""
    from graspflow.config.executors import JoblibExecutor

    frame, shapes = _cups_like(np.random.default_rng(13))
    data = stack_modalities(frame, shapes, "balanced", (frame.split == "train").to_numpy())
    methods, sizes = ("pca", "nmf", "nmfsc", "kmeans"), (4, "all")
    here = sweep(data, methods, sizes, predict_components=(4,), sparseness=0.5)
    there = sweep(data, methods, sizes, predict_components=(4,), sparseness=0.5, executor=JoblibExecutor(workers=2))
    for a, b in zip(here, there, strict=True):
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert list(here[0]["method"]) == [m for m in methods for _ in sizes]  # in the order asked, not the run order


def test_row_space_pca_and_kmeans_are_scikit_learns_on_the_features():
    from sklearn.cluster import KMeans
    from sklearn.decomposition import PCA

    from graspflow.decompose.multimodal import fit_methods

    frame, shapes = _cups_like(np.random.default_rng(11))
    X = stack_modalities(frame, shapes).X
    pca = fit_methods(X, "pca", [5, len(X)])
    reference = PCA(n_components=len(X) - 1, svd_solver="full").fit(X)
    assert np.abs(pca[len(X)].basis - reference.components_).max() < 1e-9  # signs fixed the same way
    assert np.array_equal(pca[5].basis, pca[len(X)].basis[:5])
    for k in (5, 20):
        ours = fit_methods(X, "kmeans", [k], seed=3)[k].basis
        theirs = KMeans(n_clusters=k, n_init=4, random_state=3).fit(X).cluster_centers_
        assert np.abs(ours - theirs).max() < 1e-9 * np.abs(theirs).max()  # the same clusters, in order


def test_converged_nmf_with_as_many_components_as_samples_reconstructs_them():
    from graspflow.decompose.multimodal import fit_methods

    rng = np.random.default_rng(12)
    V = np.abs(rng.normal(size=(20, 6))) @ np.abs(rng.normal(size=(6, 300))) + 0.2 * np.abs(rng.normal(size=(20, 300)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)  # each size stops at its tolerance
        fitted = fit_methods(V, "nmf", [6, 12, 20])
    errors = [nmse(V, fitted[k].reconstruct(fitted[k].encode(V))) for k in (6, 12, 20)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-4


def test_nmf_reaches_scikit_learns_objective_at_the_same_rank_and_start():
    from sklearn.decomposition import NMF

    rng = np.random.default_rng(13)
    V = np.abs(rng.normal(size=(50, 8))) @ np.abs(rng.normal(size=(8, 400))) + 0.1 * np.abs(rng.normal(size=(50, 400)))
    W0, H0 = np.abs(rng.normal(size=(8, 400))) * 0.3, np.abs(rng.normal(size=(50, 8))) * 0.3
    # a fixed 2,500 iterations: NMF crosses plateaus where an objective-decrease test would stop it early
    ours = SparseNMF(8, sparseness_encodings=None, init="custom", tol=0.0, max_iter=2500)
    H = ours.fit_transform(V, W=W0, H=H0)
    theirs = NMF(8, init="custom", solver="cd", tol=1e-10, max_iter=2500)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        H_sk = theirs.fit_transform(V, W=H0.copy(), H=W0.copy())
    objective = np.linalg.norm(V - H @ ours.components_)
    assert objective <= 1.001 * np.linalg.norm(V - H_sk @ theirs.components_)
    assert np.all(np.diff(ours.objective_) <= 1e-9 * ours.objective_[0])


def test_nmf_sc_on_repeated_columns_keeps_its_sparseness_and_equal_loadings():
    """Zero and repeated columns (binary images) are fitted once: the components come back over every column,
    equal on equal columns, zero on zero ones, and the encodings keep their sparseness exactly."""
    rng = np.random.default_rng(14)
    base = (rng.random((40, 30)) < 0.4).astype(float) * np.abs(rng.normal(size=(40, 1)))
    V = np.hstack([base, base[:, :10], np.zeros((40, 5)), base[:, 3:4]])
    model = SparseNMF(5, sparseness_encodings=0.6, random_state=1)
    H = model.fit_transform(V)
    W = model.components_
    assert np.abs(sparseness(H, axis=0) - 0.6).max() < 1e-6
    assert np.array_equal(W[:, 30:40], W[:, :10]) and np.all(W[:, 40:45] == 0)
    assert np.array_equal(W[:, 45], W[:, 3])


def test_sweep_fits_nmf_on_distinct_columns_and_expands_each_size_to_all_columns():
    """The sweep compresses the matrix once for every size: each size's components come back over every
    column, equal on equal columns and zero on zero ones, and reconstruct the uncompressed samples as
    the objective of the compressed fit says."""
    from graspflow.decompose.multimodal import fit_methods

    rng = np.random.default_rng(16)
    base = (rng.random((30, 40)) < 0.5).astype(float) * np.abs(rng.normal(size=(30, 1)))
    V = np.hstack([base, base[:, :15], np.zeros((30, 4)), base[:, 7:8]])
    fitted = fit_methods(V, "nmf", [3, 6])
    errors = []
    for k in (3, 6):
        W = fitted[k].basis
        assert W.shape == (k, V.shape[1])
        assert np.allclose(W[:, 40:55], W[:, :15], rtol=1e-12, atol=0) and np.all(W[:, 55:59] == 0)
        errors.append(np.linalg.norm(V - fitted[k].encode(V) @ W) ** 2)
    assert errors[1] < errors[0]
    compressed, where, scale = compress_columns(V)
    assert compressed.shape == (30, 40) and np.allclose(scale**2, np.bincount(where[where >= 0]))
    assert np.allclose(expand_components(compressed, where, scale), V, rtol=1e-14, atol=0)


@pytest.mark.parametrize("target", [0.0, 0.4, 0.7, 0.95])
def test_one_vector_projection_equals_the_vectorised_one(target):
    from graspflow.decompose.nmfsc import _unit_hoyer_projection

    rng = np.random.default_rng(15)
    for x in rng.normal(size=(20, 333)):
        out = np.empty_like(x)
        assert _unit_hoyer_projection(x, l1_for_sparseness(333, target) ** 2, out)
        assert np.abs(out - hoyer_projection(x, l1_for_sparseness(333, target), 1.0)[0]).max() < 1e-10
