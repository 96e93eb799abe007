"""Slow fit checks on a full-size lab session (run with `make test-slow`)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from graspflow.fit.evaluate import angle_errors_deg, rmse_deg
from graspflow.io.artifacts import read_table
from stages.main import app
from tests.conftest import lab_mocap_fit_config

pytestmark = pytest.mark.slow

VARIANTS = {
    "default": "{keypoints: false}",
    "no_soft_tissue": "{keypoints: false, calibration: {soft_tissue: false}}",
    "filter_only": "{keypoints: false, filter: {smoother: false}}",
}


@pytest.fixture(scope="module")
def session_errors(tmp_path_factory):
    """Joint-angle RMSE (deg) of one 57-grasp lab session fitted three ways."""
    root = tmp_path_factory.mktemp("slow_fit")
    errors = {}
    for name, fit in VARIANTS.items():
        config = root / f"{name}.yaml"
        config.write_text(lab_mocap_fit_config(root, run_dir=root / f"run_{name}", objects=57, seed=0, fit=fit))
        result = CliRunner().invoke(app, ["run", str(config), "-q"])
        assert result.exit_code == 0, result.output
        fitted = read_table(root / f"run_{name}" / "fit" / "joint_angles.parquet")
        truth = read_table(root / "data" / "mocap" / "truth_angles.parquet")
        errors[name] = rmse_deg(angle_errors_deg(fitted, truth))
    return errors


def test_soft_tissue_compensation_lowers_the_error_by_a_third(session_errors):
    # Measured on this recording session: 2.22 deg with soft-tissue compensation, 6.45 deg without. On the
    # whole default lab (make bench, fit_lab_rmse_deg): 1.82 deg with the smoother and compensation.
    assert session_errors["default"] < 0.7 * session_errors["no_soft_tissue"]
    assert session_errors["default"] < 2.3


def test_the_smoother_lowers_the_error(session_errors):
    # The forward filter lags fast closing movements; the smoother uses the frames after each one too.
    # Measured on this recording session: 2.22 deg smoothed, 2.30 filtered.
    assert session_errors["default"] < 0.99 * session_errors["filter_only"]
