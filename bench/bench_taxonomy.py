"""Taxonomy figures: Multiple Eigenspaces on one subject's 2280 postures, and its scaling to 100k postures
(growing on all cores, as the stage does; the result does not depend on the thread count)."""

from __future__ import annotations

import os
import time

import numpy as np
from sklearn.cluster import KMeans

from bench.harness import Figure, benchmark, figure
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.lab.postures import closing_postures
from graspflow.taxonomy.eigenspaces import MultipleEigenspaces


def _postures(n: int, seed: int = 0):
    frame = closing_postures(n // 20, np.random.default_rng(seed))
    return frame[list(INNER_HAND_JOINTS)].to_numpy(), frame["movement"].to_numpy()


def _timed_fit(n: int) -> tuple[float, MultipleEigenspaces, np.ndarray]:
    """One fit of n lab postures, timed after a small fit has compiled the kernels (a fresh clone has
    no numba cache, and compiling them takes longer than the 2,280-posture fit itself)."""
    X, movements = _postures(n)
    small, small_movements = _postures(200, seed=1)
    MultipleEigenspaces(n_jobs=-1).fit(small, groups=small_movements)
    start = time.perf_counter()
    model = MultipleEigenspaces(n_jobs=-1).fit(X, groups=movements)
    return time.perf_counter() - start, model, X


def _kmeans_seconds(X: np.ndarray, clusters: int) -> float:
    start = time.perf_counter()
    KMeans(n_clusters=max(clusters, 1), n_init=10, random_state=0).fit(X)
    return time.perf_counter() - start


@benchmark
def eigenspaces_2280() -> list[Figure]:
    """2280 postures x 24 joints: one subject of the eigenspaces paper (2 x 57 movements x 20 frames)."""
    seconds, model, X = _timed_fit(2280)
    baseline = _kmeans_seconds(X, model.n_eigenspaces_)
    return [
        figure(
            "eigenspaces_2280_seconds",
            seconds,
            "s",
            higher_is_better=False,
            baseline=f"scikit-learn KMeans, n_init=10, {model.n_eigenspaces_} clusters, same postures",
            baseline_value=baseline,
            notes=f"{model.n_eigenspaces_} eigenspaces after {model.n_cycles_} cycles",
        )
    ]


@benchmark
def eigenspaces_scaling() -> list[Figure]:
    """1k, 10k and 100k postures; the 100k figure has the bar (10 minutes)."""
    lines = []
    for n in (1_000, 10_000):
        seconds, model, _ = _timed_fit(n)
        lines.append(f"{n}: {seconds:.1f} s, {model.n_eigenspaces_} eigenspaces, {model.n_cycles_} cycles")
    seconds, model, X = _timed_fit(100_000)
    lines.append(f"100000: {seconds:.1f} s, {model.n_eigenspaces_} eigenspaces, {model.n_cycles_} cycles")
    baseline = _kmeans_seconds(X, model.n_eigenspaces_)
    return [
        figure(
            "eigenspaces_100k_seconds",
            seconds,
            "s",
            higher_is_better=False,
            baseline=f"scikit-learn KMeans, n_init=10, {model.n_eigenspaces_} clusters, same postures",
            baseline_value=baseline,
            notes="; ".join(lines) + f"; growing on all {os.cpu_count()} cores (KMeans uses them too)",
        )
    ]
