"""Joint limits in the filter: the projection of a state onto its limits, and what it does on a real hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from graspflow.fit.config import FitConfig
from graspflow.fit.ekf import project_to_limits
from graspflow.fit.run import fit_markers
from graspflow.ingest.build import ingest
from graspflow.ingest.config import IngestConfig
from graspflow.io.layouts import load_layout


def _metric(S, q, x):
    d = x - q
    return float(d @ np.linalg.solve(S, d))


def test_projection_is_the_nearest_point_within_the_limits():
    """Against scipy's bounded least squares on the whitened problem, for correlated covariances with
    several limits violated at once (where growing the active set alone stops short of the optimum)."""
    rng = np.random.default_rng(0)
    clipped_worse = 0
    for _ in range(200):
        n = int(rng.integers(2, 12))
        spread = rng.normal(size=(n, n))
        S = spread @ spread.T + 0.05 * np.eye(n)
        q = rng.normal(0.0, 1.0, n)
        lower, upper = np.full(n, -0.7), np.full(n, 0.7)
        lower[0] = -np.inf  # unbounded coordinates (the filter's velocities) move freely
        ours = project_to_limits(q, S, lower, upper)
        whiten = np.linalg.cholesky(np.linalg.inv(S)).T
        reference = lsq_linear(whiten, whiten @ q, bounds=(lower, upper), tol=1e-12).x
        assert ((ours >= lower) & (ours <= upper)).all()
        assert _metric(S, q, ours) <= _metric(S, q, reference) * (1 + 1e-7) + 1e-10
        np.testing.assert_allclose(ours, reference, atol=1e-5)
        clipped = np.clip(q, lower, upper)
        clipped_worse += _metric(S, q, clipped) > _metric(S, q, ours) * 1.01 + 1e-9
    assert clipped_worse > 100  # clipping each coordinate on its own is not the nearest point
    inside = np.array([0.1, -0.2, 0.3])
    assert (project_to_limits(inside, np.eye(3), np.full(3, -1.0), np.ones(3)) == inside).all()


# Seed 3 is the draw that clamping each limit on its own failed worst; the other two run with `make test-slow`.
@pytest.mark.parametrize("seed", [pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow), 3])
def test_the_real_qualisys_fit_holds_for_other_calibration_draws(shared_data, seed):
    """The DFKI hand (13 markers) with calibration frames drawn by other seeds than the stage test's: every
    marker within 2 mm RMS (measured 1.11-1.19 mm). With each limit clamped on its own, a thumb that drifted
    to its IP limit while its tip was hidden stayed in that wrong posture: 1.9, 2.5 and 13.7 mm for seeds
    1, 2 and 3."""
    layout, _ = load_layout("dfki_qualisys13")
    source = {
        "kind": "qualisys_tsv",
        "path": str(shared_data / "dfki_qualisys" / "recording.tsv"),
        "subject": "dfki",
        "markers": list(layout.points),
    }
    tables = {n: t.frame for n, t in ingest(IngestConfig.model_validate({"sources": [source]})).tables.items()}
    config = FitConfig.model_validate(
        {
            "layout": "dfki_qualisys13",
            "reference_label": None,
            "calibration": {"frames": 40, "offset_prior_mm": [10, 3, 3]},
            "executor": {"kind": "joblib", "workers": 1},
        }
    )
    residuals = fit_markers(tables["markers"], tables["trials"], config, seed).tables["residuals"].frame
    worst = max(np.sqrt(np.nanmean(residuals[m].to_numpy(float) ** 2)) for m in layout.points) * 1000
    assert worst < 2.0, f"seed {seed}: worst marker {worst:.2f} mm RMS"
