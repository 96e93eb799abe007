"""The real files in ../shared/data ingest with the right counts, checked against independent parses."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest

from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26, ICUB9, OPENPOSE21
from graspflow.io.artifacts import read_provenance, read_table
from graspflow.io.contactpose import (
    find_annotation_files,
    read_contactpose_annotation,
    read_contactpose_index,
)
from graspflow.io.icub import find_icub_files, read_icub_grasp
from graspflow.io.qualisys import read_qualisys_tsv
from graspflow.map.config import MapConfig
from graspflow.map.keypoints import keypoint_palm_tips
from graspflow.map.policies import map_policies, policy_rebuild_error
from graspflow.map.run import Retargeter
from graspflow.robot.hand import load_hand
from stages.main import app

pytestmark = pytest.mark.shared


def test_qualisys_recording_counts_and_gaps(shared_data):
    path = shared_data / "dfki_qualisys" / "recording.tsv"
    rec = read_qualisys_tsv(path)
    assert rec.positions_m.shape == (6000, 21, 3)
    assert rec.rate_hz == 100.0
    assert rec.labels[:4] == ("hand_top", "hand_left", "hand_right", "thumb_tip")
    # Independent parse with the csv module: values in mm, 'nan' where a marker was not seen.
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream, delimiter="\t"))[12:]
    raw = np.array([[float(v) for v in row[2:]] for row in rows]).reshape(6000, 21, 3)
    np.testing.assert_allclose(rec.positions_m, raw / 1000.0, rtol=0, atol=1e-12, equal_nan=True)
    thumb_gaps = np.isnan(rec.positions_m[:, rec.labels.index("thumb_tip")]).any(axis=1)
    assert thumb_gaps.sum() == np.isnan(raw[:, 3]).any(axis=1).sum() == 493  # about 8 % of frames
    assert 0.07 < thumb_gaps.mean() < 0.09
    np.testing.assert_allclose(rec.time_s, np.arange(6000) / 100.0, atol=1e-9)


def test_contactpose_grasps_and_valid_hands(shared_data):
    folder = shared_data / "contactpose"
    grasps = {}
    for path in find_annotation_files(folder):
        g = read_contactpose_annotation(path)
        grasps.setdefault((g.participant, g.object, g.intent), []).append(g)
    assert sorted(grasps) == [(1, "camera", "use"), (28, "light_bulb", "use"), (39, "ps_controller", "use")]
    valid = {key: {h.side for h in versions[0].hands} for key, versions in grasps.items()}
    assert valid == {
        (1, "camera", "use"): {"left", "right"},
        (28, "light_bulb", "use"): {"right"},
        (39, "ps_controller", "use"): {"left", "right"},
    }
    raw = json.loads((folder / "full28_use_light_bulb.json").read_text())
    right = read_contactpose_annotation(folder / "full28_use_light_bulb.json").hands[0]
    np.testing.assert_array_equal(right.joints_m, np.array(raw["hands"][1]["joints"]))
    index = read_contactpose_index(folder / "datapoints.json")
    assert len(index) == 2306
    assert (index["intent"] == "use").sum() == 1229 and (index["intent"] == "handoff").sum() == 1077


def test_every_icub_file_has_nine_joints_per_slice(shared_data):
    files = find_icub_files(shared_data / "icub_grasp" / "iCubGraspDataset")
    assert len(files) == 230
    for path in files:
        grasp = read_icub_grasp(path)
        lines = [line for line in path.read_text().splitlines() if line.strip()]
        n_slices = (len(lines) - 1) // 7
        assert grasp.encoders_deg.shape == (n_slices, len(ICUB9))
        np.testing.assert_array_equal(grasp.encoders_deg[-1], np.array(lines[1 + 7 * (n_slices - 1)].split(), float))
        assert grasp.taxels.shape == (n_slices, 5, 12)


def test_ingest_stage_on_all_real_recordings(shared_data, menagerie_root, tmp_path, runner):
    config = tmp_path / "real.yaml"
    config.write_text(f"""
run_dir: {tmp_path / "run"}
ingest:
  sources:
    - {{kind: qualisys_tsv, path: {shared_data}/dfki_qualisys/recording.tsv, subject: dfki, object: pillow}}
    - {{kind: contactpose, path: {shared_data}/contactpose, index: {shared_data}/contactpose/datapoints.json}}
    - {{kind: icub_grasp, path: {shared_data}/icub_grasp/iCubGraspDataset}}
""")
    result = runner.invoke(app, ["run", str(config), "--quiet"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "run" / "ingest"
    markers = read_table(out / "markers.parquet")
    assert len(markers) == 6000 and sum(c.endswith("_x") for c in markers.columns) == 21
    assert markers["thumb_tip_x"].isna().sum() == 493
    assert markers["hand_top_x"].dtype == np.float32
    keypoints = read_table(out / "keypoints.parquet")
    assert len(keypoints) == 5
    assert all(f"{k}_{a}" in keypoints.columns for k in OPENPOSE21 for a in "xyz")
    # the map stage's palm frame of each real hand, left hands mirrored: the little fingertip lies ulnar of
    # the index fingertip and the middle fingertip a hand's length out, on both sides
    grasps = keypoints.rename(columns={"hand": "side"})
    assert set(grasps.side) == {"left", "right"}
    tips = keypoint_palm_tips(grasps)
    assert np.all(tips[:, 4, 1] < tips[:, 1, 1])
    assert np.all((np.linalg.norm(tips[:, 2], axis=1) > 0.08) & (np.linalg.norm(tips[:, 2], axis=1) < 0.22))
    # the real left hands onto the left Allegro equal them mirrored onto the right one (spread negated)
    from graspflow.map.keypoints import keypoint_grasps, map_keypoint_postures

    real = keypoint_grasps(keypoints, read_table(out / "trials.parquet"), None)
    right, left = (
        Retargeter(load_hand(n, menagerie_root=menagerie_root), MapConfig()) for n in ("allegro", "allegro_left")
    )
    both, _ = map_keypoint_postures(real, None, {"allegro": right}, ["position"], {"allegro": left})
    mirrored, _ = map_keypoint_postures(real, None, {"allegro": right}, ["position"])
    on_left = both[both.hand == "allegro_left"].sort_values(["subject", "session", "trial"])
    assert len(on_left) == int((real.side == "left").sum()) >= 1
    assert set(both[both.hand == "allegro"].side) == {"right"}
    same = mirrored[mirrored.side == "left"].sort_values(["subject", "session", "trial"])
    flip = np.array([-1.0 if j.endswith("j0") and not j.startswith("th") else 1.0 for j in left.hand.joints])
    columns = [f"q_{j}" for j in left.hand.joints]
    np.testing.assert_allclose(on_left[columns].to_numpy() * flip, same[columns].to_numpy(), atol=1e-6)
    np.testing.assert_allclose(on_left.tip_error_mean_m, same.tip_error_mean_m, atol=1e-9)
    angles = read_table(out / "joint_angles.parquet")
    assert list(angles.columns[5:]) == list(ICUB9)
    assert np.nanmax(np.abs(angles[list(ICUB9)].to_numpy())) < np.pi  # degrees became radians
    trials = read_table(out / "trials.parquet")
    assert (trials["kind"] == "icub_grasp").sum() == 230
    assert (trials["kind"] == "contactpose").sum() == 3
    assert trials.groupby(["subject", "session", "trial"]).ngroups == len(trials)


def test_mm_declared_as_m_on_the_real_recording(shared_data):
    from graspflow.errors import InputError
    from graspflow.io.markers import check_markers

    rec = read_qualisys_tsv(shared_data / "dfki_qualisys" / "recording.tsv", units="m")
    with pytest.raises(InputError, match=r"implausible hand size.*millimetres declared as metres"):
        check_markers(rec, "m")


def test_fit_stage_on_the_real_recordings(shared_data, tmp_path, runner):
    """The Qualisys hand and the three ContactPose grasps through grasp-fit (figures in the notes)."""
    markers = (
        "hand_top hand_left hand_right thumb_tip thumb_middle index_tip index_middle middle_tip middle_middle "
        "ring_tip ring_middle little_tip little_middle"
    ).split()
    config = tmp_path / "fit.yaml"
    config.write_text(f"""
run_dir: {tmp_path / "run"}
ingest:
  sources:
    - {{kind: qualisys_tsv, path: {shared_data}/dfki_qualisys/recording.tsv, subject: dfki,
       markers: [{", ".join(markers)}]}}
    - {{kind: contactpose, path: {shared_data}/contactpose}}
fit:
  layout: dfki_qualisys13
  reference_label: null
  calibration: {{frames: 40, offset_prior_mm: [10, 3, 3]}}
  executor: {{kind: joblib, workers: 1}}
decompose: {{methods: [pca, ica], components: 3, postures: {{source: keypoint_angles}}}}
""")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "run" / "fit"
    angles = read_table(out / "joint_angles.parquet")
    assert len(angles) == 6000 and np.isfinite(angles["index_pip_flex"]).all()
    assert angles["nis"].median() < 2.0  # no divergence: innovations stay consistent with the noise model
    residuals = read_table(out / "residuals.parquet")
    rms_mm = {m: float(np.sqrt(np.nanmean(residuals[m].to_numpy(float) ** 2)) * 1000) for m in markers}
    # Measured 0.63 mm mean, 1.22 mm at worst (the ring's proximal marker); the bar is 3 mm on the finger
    # markers. Clamping a joint at its limit alone left 2.5 mm on the ring tip.
    assert max(rms_mm.values()) < 2.0 and np.mean(list(rms_mm.values())) < 1.0
    lower, upper = human_limits(GABICCINI26)
    fitted = angles[list(GABICCINI26)].to_numpy()
    assert ((fitted >= lower - 1e-9) & (fitted <= upper + 1e-9)).all()  # no joint outside its limits
    keypoints = read_table(out / "keypoint_angles.parquet")
    assert len(keypoints) == 5
    assert (keypoints["residual_rms_m"] < 0.005).all()  # <= 5 mm per ContactPose hand
    # the contactpose paper's synergies on the fitted hands, over contactpose23 (the fit holds the thumb rotation)
    synergies = tmp_path / "run" / "decompose" / "synergies.parquet"
    assert read_provenance(synergies)["extra"]["joints"] == list(CONTACTPOSE23)
    X = keypoints[list(CONTACTPOSE23)].to_numpy()
    singular = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    variance = read_table(tmp_path / "run" / "decompose" / "pca_variance.parquet")
    np.testing.assert_allclose(
        variance.cumulative_variance_ratio, np.cumsum(singular**2 / np.sum(singular**2))[: len(variance)], atol=1e-9
    )
    # the report's real-recordings section shows these residuals, labelled as real recordings
    report = tmp_path / "report.yaml"
    report.write_text(
        f"run_dir: {tmp_path / 'report'}\nreport: {{sections: [real], real_recordings: {tmp_path / 'run'}}}\n"
    )
    result = runner.invoke(app, ["report", str(report), "-q"])
    assert result.exit_code == 0, result.output
    html = (tmp_path / "report" / "reports" / "index.html").read_text()
    assert '<span class="label">real recordings</span>' in html
    for marker, value in rms_mm.items():
        cell = re.search(rf"<td [^>]*&quot;column&quot;: &quot;{marker}&quot;[^>]*>([0-9.]+)</td>", html)
        assert cell is not None and cell.group(1) == f"{value:.2f}", marker
    assert "decompose/temporal_rmse.parquet is missing: run the decompose stage" in html


def test_temporal_synergies_of_the_real_icub_recordings(shared_data, tmp_path, runner):
    """The kinaesthetic paper on the iCub Grasp Dataset's book grasps through ingest and grasp-decompose."""
    config = tmp_path / "icub.yaml"
    config.write_text(f"""
run_dir: {tmp_path / "run"}
ingest:
  sources:
    - {{kind: icub_grasp, path: {shared_data}/icub_grasp/iCubGraspDataset, objects: [book]}}
decompose:
  methods: []
  temporal: {{subject: icub, primitives: 3, clusters: 7}}
""")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "run" / "decompose"
    rmse = read_table(out / "temporal_rmse.parquet")
    assert rmse.trial.nunique() == 20 and set(rmse.primitives) == set(range(1, 10))
    worst = rmse.groupby("primitives").rmse_percent.max()
    # the kinaesthetic paper (its cuboid): 11.6 % with 2 primitives, 9.5 % with 3; these shorter recordings need less
    assert worst[2] < 11.6 and worst[3] < 9.5 and worst[1] > worst[2] > worst[3]
    policy = read_table(out / "temporal_policy.parquet")
    assert len(policy) == 100 and set(policy.object) == {"book"}
    assert np.isfinite(policy.drop(columns=["object", "t"]).to_numpy(dtype=float)).all()
    assert (out / "figures" / "temporal_rmse.png").is_file() and (
        out / "figures" / "temporal_policy_splines.png"
    ).is_file()
    # the map stage's reading of the policy: rebuilt from primitives and milestones it is decompose's
    primitives, milestones = (read_table(out / f"temporal_{t}.parquet") for t in ("primitives", "milestones"))
    assert policy_rebuild_error(primitives, milestones, policy) <= 1e-9
    icub, rbo = load_hand("icub"), load_hand("rbo3")
    retargeters = {"icub": Retargeter(icub, MapConfig()), "rbo3": Retargeter(rbo, MapConfig())}
    times = np.sort(policy.t.unique())
    mapped = map_policies(primitives, milestones, times, icub, retargeters, ["position"], (1, 2, 3))
    assert set(zip(mapped.hand, mapped.method, strict=True)) == {("icub", "joint"), ("rbo3", "position")}
    # on the iCub a motor's control is the policy's encoder angle, within the motor's range
    on_icub = mapped[(mapped.hand == "icub") & (mapped.k == 3)].sort_values("t")
    low, high = icub.model.actuator_ctrlrange.T
    expected = np.clip(policy.sort_values("t")[list(ICUB9)].to_numpy(dtype=float), low, high)
    np.testing.assert_allclose(on_icub[[f"ctrl_{a}" for a in icub.actuators]].to_numpy(), expected, atol=1e-9)
    # fewer primitives, a different policy; every hand posture inside its limits
    one = mapped[(mapped.hand == "icub") & (mapped.k == 1)].sort_values("t")
    assert np.max(np.abs(one[[f"ctrl_{a}" for a in icub.actuators]].to_numpy() - expected)) > np.deg2rad(2)
    q = mapped[mapped.hand == "rbo3"][[f"q_{j}" for j in rbo.joints]].to_numpy()
    assert np.all(q >= rbo.lower - 1e-9) and np.all(q <= rbo.upper + 1e-9)
