"""Slow fit checks on a full-size lab session (run with `make test-slow`)."""

from __future__ import annotations

import pytest

from graspflow.fit.evaluate import angle_errors_deg, rmse_deg
from graspflow.io.artifacts import read_table
from stages.main import app

pytestmark = pytest.mark.slow

CONFIG = """
run_dir: {root}/run_{sta}
seed: 0
lab:
  out_dir: {root}/data
  mocap: {{subjects: 1, sessions: 1, objects: 57}}
  contactpose: null
  icub: null
  cups: null
ingest:
  sources:
    - {{kind: c3d, path: {root}/data/mocap/S1_session1.c3d, subject: S1,
       segmentation: {{kind: table, path: {root}/data/mocap/S1_session1_trials.csv}}}}
fit:
  keypoints: false
  calibration: {{soft_tissue: {sta}}}
"""


def test_soft_tissue_compensation_lowers_the_error_by_a_third(tmp_path, runner):
    errors = {}
    for sta in ("true", "false"):
        config = tmp_path / f"{sta}.yaml"
        config.write_text(CONFIG.format(root=tmp_path, sta=sta))
        result = runner.invoke(app, ["run", str(config), "-q"])
        assert result.exit_code == 0, result.output
        fitted = read_table(tmp_path / f"run_{sta}" / "fit" / "joint_angles.parquet")
        truth = read_table(tmp_path / "data" / "mocap" / "truth_angles.parquet")
        errors[sta] = rmse_deg(angle_errors_deg(fitted, truth))
    # Measured on the default lab (2 subjects x 2 sessions): 2.16 deg with, 6.36 deg without.
    assert errors["true"] < 0.7 * errors["false"]
    assert errors["true"] < 3.0
