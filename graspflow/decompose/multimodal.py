"""Multimodal decomposition and prediction of missing modalities (the multimodal paper, sections 3.3 and 3.4).

Each grasp sample is one vector: depth image, object silhouette, contact areas, the 27 hand markers
and the grasp type's one-hot code, each modality multiplied by a weight. Decompositions learned on the
training objects reconstruct the test objects from all modalities (Table 1), or from the measured
ones only (depth, silhouette, grasp type), predicting the contact areas and the hand (Table 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.config.executors import DaskExecutor, JoblibExecutor, map_jobs
from graspflow.errors import InputError

MODALITIES = ("depth", "silhouette", "contact", "markers", "grasp_onehot")
MEASURED = ("depth", "silhouette", "grasp_onehot")  # the multimodal paper, 3.4: what a robot sees and is told
FINGERTIP_MARKERS = ("thumb_nail", "index_nail", "middle_nail", "ring_nail", "little_nail")


@dataclass(frozen=True)
class MultimodalData:
    """Stacked, weighted, non-negative vectors and where each modality sits in them."""

    X: np.ndarray  # (n_samples, n_features), weighted and shifted to be non-negative
    slices: dict[str, slice]
    weights: dict[str, float]
    shift: np.ndarray  # per-feature shift added after weighting (markers only)
    samples: pd.DataFrame  # object, grasp_type, split per row
    shapes: dict

    def columns(self, modalities) -> np.ndarray:
        return np.concatenate([np.arange(self.slices[m].start, self.slices[m].stop) for m in modalities])


def stack_modalities(
    frame: pd.DataFrame, shapes: dict, weights: dict[str, float] | str = "balanced", train: np.ndarray | None = None
) -> MultimodalData:
    """One row per sample. ``balanced`` weights give every modality the same mean squared norm on the
    training samples, so the 3-element grasp type counts as much as a 14,400-pixel image. The markers
    (metres in the cup frame, of either sign) are shifted by their training minimum: NMF needs
    non-negative data, and images and one-hot codes already are."""
    missing = [m for m in MODALITIES if m not in frame.columns]
    if missing:
        raise InputError(f"multimodal data: no column {missing[0]!r} (expected {', '.join(MODALITIES)})")
    train = np.ones(len(frame), dtype=bool) if train is None else train
    blocks, slices, start, used = [], {}, 0, {}
    for modality in MODALITIES:
        block = np.stack(frame[modality].to_numpy()).astype(np.float64)
        if isinstance(weights, str):
            energy = np.mean(np.sum(block[train] ** 2, axis=1))
            weight = 1.0 / np.sqrt(energy) if energy > 0 else 1.0
        else:
            weight = float(weights.get(modality, 1.0))
        used[modality] = weight
        blocks.append(block * weight)
        slices[modality] = slice(start, start + block.shape[1])
        start += block.shape[1]
    X = np.hstack(blocks)
    shift = np.zeros(X.shape[1])
    markers = slices["markers"]
    shift[markers] = -X[train, markers].min(axis=0)
    X = np.maximum(X + shift, 0.0)
    return MultimodalData(
        X, slices, used, shift, frame[["object", "grasp_type", "split"]].reset_index(drop=True), shapes
    )


def nmse(X: np.ndarray, R: np.ndarray) -> float:
    """The multimodal paper's Eq. 1: mean over samples of ||x - r||^2 / ||x||^2."""
    return float(np.mean(np.sum((X - R) ** 2, axis=1) / np.maximum(np.sum(X**2, axis=1), 1e-300)))


class _Method:
    """A fitted decomposition of the multimodal paper behind one face: encode (from some columns), reconstruct."""

    def __init__(self, name: str, mean: np.ndarray, basis: np.ndarray):
        self.name, self.mean, self.basis = name, mean, basis

    def encode(self, X: np.ndarray, columns: np.ndarray | None = None) -> np.ndarray:
        """Encodings of ``X`` from the given feature columns only (all when None)."""
        from graspflow.decompose.nmfsc import nonnegative_encodings

        if self.name == "pca" and columns is None:  # orthonormal components: least squares is the projection
            return (X - self.mean) @ self.basis.T
        cols = np.arange(X.shape[1]) if columns is None else columns
        part, basis, mean = X[:, cols], self.basis[:, cols], self.mean[cols]
        if self.name == "kmeans":  # the nearest prototype: a one-hot encoding
            return np.eye(len(basis))[np.argmin(_distances(part, basis), axis=1)]
        if self.name == "pca":  # least squares in the measured coordinates
            return np.linalg.lstsq(basis.T, (part - mean).T, rcond=None)[0].T
        return nonnegative_encodings(part, basis)  # non-negative least squares (the multimodal paper, 3.4)

    def reconstruct(self, H: np.ndarray) -> np.ndarray:
        return self.mean + H @ self.basis


def _row_space(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """X = Y Q^T with Q (n_features, r) orthonormal and Y = X Q (n_samples, r), r = min(X.shape): the samples
    in coordinates of the space they span, where every distance between them and their means is the same."""
    Q, R = np.linalg.qr(X.T)
    return R.T, Q


def _new_components(X: np.ndarray, H: np.ndarray, W: np.ndarray, count: int) -> np.ndarray:
    """Starting components for ``count`` more: the positive residuals of the samples the current ones
    reconstruct worst (relative error, as Eq. 1 weighs them; ties to the first sample)."""
    R = X - H @ W
    error = np.einsum("ij,ij->i", R, R) / np.maximum(np.einsum("ij,ij->i", X, X), 1e-300)
    worst = np.argsort(-error, kind="stable")[:count]
    return np.maximum(R[worst], 0.0)


def fit_methods(
    X: np.ndarray,
    method: str,
    sizes: list[int],
    *,
    seed: int = 0,
    max_iter: int = 2000,
    tol: float = 1e-4,
    sparseness: float = 0.7,
) -> dict[int, _Method]:
    """``method`` fitted to the training samples X with each number of components in ``sizes``.

    PCA is one full decomposition whose first k components serve every k. k-Means runs in the samples'
    row space (as many coordinates as samples instead of 31,690 features: the same distances, so the same
    clusters), its centroids mapped back. NMF and NMF-SC (Hoyer's constraint on the encodings, the components free)
    grow: each size starts from the previous
    size's factors plus new components from the worst-reconstructed samples, so a larger basis starts
    where the smaller one ended and its training error cannot come out higher."""
    from sklearn.cluster import KMeans
    from sklearn.utils.extmath import svd_flip

    from graspflow.decompose.columns import compress_columns, expand_components
    from graspflow.decompose.nmfsc import SparseNMF

    sizes = sorted({min(int(k), len(X)) for k in sizes})
    fitted: dict[int, _Method] = {}
    if method == "pca":
        # scikit-learn's full-SVD PCA, computed in the row space: the centred samples X - mean = Y Q^T, so
        # the SVD Y = U S V^T gives X - mean = U S (Q V)^T, the same principal axes from a square SVD.
        mean = X.mean(axis=0)
        Y, Q = _row_space(X - mean)
        U, _, Vt = np.linalg.svd(Y, full_matrices=False)
        axes = svd_flip(U, Vt @ Q.T, u_based_decision=False)[1]
        rank = min(len(X) - 1, X.shape[1])
        for k in sizes:
            fitted[k] = _Method("pca", mean, axes[: min(k, rank)])
    elif method == "kmeans":
        Y, Q = _row_space(X)
        # scikit-learn's tolerance is relative to the mean variance per feature: the same tolerance in
        # the original features' terms (the total variance is the same in both coordinates).
        tol_kmeans = 1e-4 * Y.shape[1] / X.shape[1]
        for k in sizes:
            model = KMeans(n_clusters=k, n_init=4, random_state=seed, tol=tol_kmeans).fit(Y)
            fitted[k] = _Method("kmeans", np.zeros(X.shape[1]), model.cluster_centers_ @ Q.T)
    elif method in ("nmf", "nmfsc"):
        # Both leave the components free, so they are fitted once to X's distinct non-zero columns (exact:
        # see compress_columns) and expanded for each size, instead of compressing X again for each.
        full_X, (X, where, scale) = X, compress_columns(X)
        H = W = None
        for k in sizes:
            model = SparseNMF(
                k,
                sparseness_encodings=sparseness if method == "nmfsc" else None,
                max_iter=max_iter,
                tol=tol,
                init="random" if H is None else "custom",
                random_state=seed,
            )
            if H is not None:
                W = np.vstack([W, _new_components(X, H, W, k - len(W))])
                H = np.hstack([H, np.zeros((len(H), k - H.shape[1]))])
            H = model.fit_transform(X, W=W, H=H)
            W = model.components_
            fitted[k] = _Method(method, np.zeros(full_X.shape[1]), expand_components(W, where, scale))
    else:
        raise ValueError(f"unknown multimodal method {method!r}")
    return fitted


def _distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    return (A**2).sum(axis=1)[:, None] - 2.0 * A @ B.T + (B**2).sum(axis=1)[None]


def contact_centroids(contact: np.ndarray, shape) -> np.ndarray:
    """(row, column) centroid in pixels of each (non-negative part of a) contact image."""
    images = np.maximum(contact, 0.0).reshape(len(contact), *shape)
    rows, cols = np.indices(shape)
    mass = images.sum(axis=(1, 2))
    safe = np.where(mass > 0, mass, 1.0)
    centre = np.stack([(images * rows).sum(axis=(1, 2)) / safe, (images * cols).sum(axis=(1, 2)) / safe], axis=1)
    return np.where(mass[:, None] > 0, centre, np.nan)


def fingertip_positions(data: MultimodalData, X: np.ndarray) -> np.ndarray:
    """Fingertip markers (n, 5, 3) in metres, undoing the weight and shift of the markers block."""
    names = list(data.shapes["marker_names"])
    block = X[:, data.slices["markers"]] - data.shift[data.slices["markers"]]
    xyz = (block / data.weights["markers"]).reshape(len(X), -1, 3)
    return xyz[:, [names.index(n) for n in FINGERTIP_MARKERS]]


# The sweep's methods from the longest to the shortest (measured on the lab's cups), so that on two workers
# NMF and NMF-SC start at once and k-means and PCA fill in beside them.
_LONGEST_FIRST = ("nmf", "nmfsc", "kmeans", "pca")


def sweep(
    data: MultimodalData,
    methods: tuple[str, ...],
    components: tuple[int | str, ...],
    *,
    predict_components: tuple[int, ...] = (150, 250),
    seed: int = 0,
    max_iter: int = 2000,
    tol: float = 1e-4,
    sparseness: float = 0.7,
    executor: JoblibExecutor | DaskExecutor | None = None,
    progress=lambda items: items,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 1 (NMSE from all modalities, train and test) and Table 2 (encodings from the measured
    modalities: NMSE of all (AM) and measured (MM) modalities, contact-centroid error E_m in pixels and
    fingertip error E_t in mm), training on the ``train`` split's objects and testing on the others.

    Each method is one job on ``executor`` (default: in this process); a job computes with one BLAS thread,
    so the tables are the same wherever and beside whatever it runs."""
    train = (data.samples["split"] == "train").to_numpy()
    if train.all() or not train.any():
        raise InputError("multimodal data: need samples of both splits (train and test objects)")
    order = sorted(methods, key=lambda m: _LONGEST_FIRST.index(m) if m in _LONGEST_FIRST else len(_LONGEST_FIRST))
    jobs = [(data, m, components, predict_components, seed, max_iter, tol, sparseness) for m in order]
    results = dict(
        zip(order, map_jobs(executor or JoblibExecutor(workers=1), method_tables, jobs, progress), strict=True)
    )
    table1 = {(m, k): row for m in methods for k, row in results[m][0].items()}
    table2 = {(m, k): row for m in methods for k, row in results[m][1].items()}
    keys = [(m, str(k)) for m in methods for k in components]
    return (
        pd.DataFrame([{"method": m, "components": k, **table1[m, k]} for m, k in keys]),
        pd.DataFrame([{"method": m, "components": k, **table2[m, k]} for m, k in keys if (m, k) in table2]),
    )


def method_tables(
    data: MultimodalData,
    method: str,
    components: tuple[int | str, ...],
    predict_components: tuple[int, ...],
    seed: int,
    max_iter: int,
    tol: float,
    sparseness: float,
) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, float]]]:
    """One method's rows of Table 1 and Table 2, by number of components, computed with one BLAS thread."""
    from threadpoolctl import threadpool_limits

    train = (data.samples["split"] == "train").to_numpy()
    X_train, X_test = data.X[train], data.X[~train]
    measured = data.columns(MEASURED)
    sizes = [len(X_train) if k == "all" else int(k) for k in components]
    table1, table2 = {}, {}
    with threadpool_limits(1):
        fitted = fit_methods(X_train, method, sizes, seed=seed, max_iter=max_iter, tol=tol, sparseness=sparseness)
        for k, n_components in zip(components, sizes, strict=True):
            model = fitted[min(n_components, len(X_train))]
            table1[str(k)] = {
                f"nmse_{split}": nmse(X, model.reconstruct(model.encode(X)))
                for split, X in (("train", X_train), ("test", X_test))
            }
            if k != "all" and int(k) in predict_components:
                table2[str(k)] = _predicted(data, model, X_train, X_test, measured)
    return table1, table2


def _predicted(data: MultimodalData, model: _Method, X_train, X_test, measured) -> dict[str, float]:
    """Table 2's figures of one fitted decomposition: every modality from the measured ones."""
    contact_shape = tuple(data.shapes["contact"])
    entry = {}
    for split, X in (("train", X_train), ("test", X_test)):
        R = model.reconstruct(model.encode(X, measured))
        entry[f"nmse_all_{split}"] = nmse(X, R)
        entry[f"nmse_measured_{split}"] = nmse(X[:, measured], R[:, measured])
        truth_c = contact_centroids(X[:, data.slices["contact"]], contact_shape)
        found_c = contact_centroids(R[:, data.slices["contact"]], contact_shape)
        entry[f"contact_error_px_{split}"] = float(np.nanmean(np.linalg.norm(truth_c - found_c, axis=1)))
        tips = np.linalg.norm(fingertip_positions(data, X) - fingertip_positions(data, R), axis=2)
        entry[f"fingertip_error_mm_{split}"] = float(1000.0 * tips.mean())
    return entry


# The multimodal paper's Tables 1 and 2 (NMSE x 1e3), for the report to set beside ours.
PAPER_TABLE1 = {
    "train": {
        "kmeans": [75.7, 49.4, 31.7, 18.3, 10.8, 0.0],
        "pca": [39.1, 20.4, 11.7, 6.4, 2.8, 0.0],
        "nmf": [52.1, 31.1, 20.2, 12.1, 7.8, 2.5],
        "nmfsc": [55.9, 32.5, 20.4, 11.5, 7.1, 1.8],
    },
    "test": {
        "kmeans": [163.2, 167.6, 165.5, 176.0, 174.1, 179.0],
        "pca": [91.7, 80.3, 74.2, 70.8, 68.0, 65.6],
        "nmf": [107.1, 97.8, 94.7, 95.1, 94.9, 98.2],
        "nmfsc": [111.0, 104.3, 102.3, 102.2, 99.1, 102.4],
    },
}
PAPER_TABLE1_COMPONENTS = ("50", "100", "150", "200", "250", "all")
# Table 2: (AM 150, AM 250, MM 150, MM 250, E_m 150, E_m 250, E_t 150, E_t 250)
PAPER_TABLE2 = {
    "train": {
        "kmeans": [37.3, 13.2, 63.4, 23.4, 1.79, 0.76, 6.2, 2.5],
        "pca": [25.2, 5.5, 61.5, 13.8, 1.13, 0.21, 8.1, 3.2],
        "nmf": [35.4, 11.4, 78.2, 23.7, 2.64, 0.76, 9.1, 3.9],
        "nmfsc": [25.7, 8.8, 48.2, 17.0, 1.50, 0.56, 13.6, 4.7],
    },
    "test": {
        "kmeans": [195, 228, 293, 354, 5.3, 5.8, 21.8, 23.1],
        "pca": [162, 158, 340, 337, 8.7, 7.8, 27.3, 25.5],
        "nmf": [207, 161, 455, 309, 13.2, 10.2, 31.6, 25.9],
        "nmfsc": [151, 139, 258, 233, 5.5, 5.3, 52.0, 33.2],
    },
}
