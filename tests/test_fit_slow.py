"""Slow fit checks on a full-size lab session (run with `make test-slow`)."""

from __future__ import annotations

import pytest

from graspflow.fit.evaluate import angle_errors_deg, rmse_deg
from graspflow.io.artifacts import read_table
from stages.main import app
from tests.conftest import lab_mocap_fit_config

pytestmark = pytest.mark.slow


def test_soft_tissue_compensation_lowers_the_error_by_a_third(tmp_path, runner):
    errors = {}
    for sta in ("true", "false"):
        config = tmp_path / f"{sta}.yaml"
        config.write_text(
            lab_mocap_fit_config(
                tmp_path,
                run_dir=tmp_path / f"run_{sta}",
                objects=57,
                seed=0,
                fit=f"{{keypoints: false, calibration: {{soft_tissue: {sta}}}}}",
            )
        )
        result = runner.invoke(app, ["run", str(config), "-q"])
        assert result.exit_code == 0, result.output
        fitted = read_table(tmp_path / f"run_{sta}" / "fit" / "joint_angles.parquet")
        truth = read_table(tmp_path / "data" / "mocap" / "truth_angles.parquet")
        errors[sta] = rmse_deg(angle_errors_deg(fitted, truth))
    # Measured on the default lab (2 subjects x 2 sessions): 2.16 deg with, 6.36 deg without.
    assert errors["true"] < 0.7 * errors["false"]
    assert errors["true"] < 3.0
