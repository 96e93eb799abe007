"""The fit stage: analytic Jacobians, the EKF step against filterpy, calibration, lab accuracy, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter

from graspflow.errors import ConfigError
from graspflow.fit.calibration import calibrate
from graspflow.fit.config import CalibrationSettings
from graspflow.fit.ekf import predict, smooth, update
from graspflow.fit.evaluate import angle_errors_deg, rmse_deg
from graspflow.hand.model import LENGTH_SEGMENTS, HandGeometry, HandModel, human_tree
from graspflow.io.artifacts import read_table
from graspflow.io.layouts import load_layout
from stages.main import app
from tests.conftest import lab_mocap_fit_config


@pytest.fixture(scope="module")
def model():
    layout, _ = load_layout("lab27")
    m = HandModel.create(layout)
    m.sta[:] = np.random.default_rng(0).normal(0.0, 0.004, m.sta.shape)  # exercise the skin terms too
    return m


def _random_posture(rng, n=32):
    lower, upper = human_tree().bounds()
    q = np.r_[rng.normal(0, 0.05, 3), rng.normal(0, 0.5, 3), np.zeros(n - 6)]
    q[6:] = rng.uniform(lower[6:], upper[6:])
    return q


def test_marker_jacobian_matches_finite_differences(model):
    rng = np.random.default_rng(1)
    arrays = model.arrays()
    for _ in range(5):
        q = _random_posture(rng)
        points, jac = model.points_and_jacobian(q, arrays)
        numeric = np.empty_like(jac)
        for j in range(len(q)):
            step = np.zeros_like(q)
            step[j] = 1e-6
            plus, _ = model.points_and_jacobian(q + step, arrays)
            minus, _ = model.points_and_jacobian(q - step, arrays)
            numeric[:, j] = (plus - minus).ravel() / 2e-6
        np.testing.assert_allclose(jac, numeric, atol=1e-8)
        np.testing.assert_allclose(model.points(q)[0], points, atol=1e-15)


def test_ekf_step_equals_filterpy(model):
    """One predict + update of graspflow's information-form EKF against filterpy's textbook EKF."""
    rng = np.random.default_rng(2)
    arrays = model.arrays()
    n, dt, r2 = 32, 1 / 480, 0.0015**2
    accel = np.r_[np.full(3, 10.0), np.full(3, 200.0), np.full(26, 400.0)] ** 2
    x = np.r_[_random_posture(rng), rng.normal(0, 0.5, n)]
    spread = rng.normal(size=(2 * n, 2 * n))
    P = spread @ spread.T * 1e-4 + np.eye(2 * n) * 1e-4
    z = model.points_and_jacobian(x[:n] + rng.normal(0, 0.01, n), arrays)[0].ravel()
    reference = ExtendedKalmanFilter(dim_x=2 * n, dim_z=z.size)
    reference.x, reference.P = x.copy(), P.copy()
    reference.F = np.block([[np.eye(n), dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    q = np.diag(accel)
    reference.Q = np.block([[q * dt**4 / 4, q * dt**3 / 2], [q * dt**3 / 2, q * dt**2]])
    reference.R = np.eye(z.size) * r2
    reference.predict()
    reference.update(
        z,
        lambda s: np.c_[model.points_and_jacobian(s[:n], arrays)[1], np.zeros((z.size, n))],
        lambda s: model.points_and_jacobian(s[:n], arrays)[0].ravel(),
    )
    ours_x, ours_P = x.copy(), P.copy()
    predict(ours_x, ours_P, dt, accel)
    points, jac = model.points_and_jacobian(ours_x[:n], arrays)
    nis, _, _ = update(ours_x, ours_P, np.ascontiguousarray(jac), z - points.ravel(), r2)
    np.testing.assert_allclose(ours_x, reference.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours_P, reference.P, rtol=0, atol=1e-9)
    assert nis == pytest.approx(reference.y @ np.linalg.solve(reference.S, reference.y), rel=1e-9)
    assert np.allclose(ours_P, ours_P.T) and np.linalg.eigvalsh(ours_P).min() > 0


def test_smoother_equals_filterpys_rts_smoother():
    """graspflow's adjoint-form smoother against filterpy's textbook Rauch-Tung-Striebel smoother on
    one filter run with random Jacobians, missing frames and joint-limit clamps."""
    from filterpy.kalman import rts_smoother

    rng = np.random.default_rng(5)
    n, T, dt, r2 = 5, 2000, 0.01, 0.002**2
    accel = rng.uniform(1.0, 30.0, n) ** 2
    x, P = rng.normal(0, 0.3, 2 * n), np.eye(2 * n) * 0.05
    x_filt, P_filt = np.empty((T, 2 * n)), np.empty((T, 2 * n, 2 * n))
    x_pred, P_pred = np.empty((T, 2 * n)), np.empty((T, 2 * n, 2 * n))
    gain_C, gain_g = np.zeros((T, n, n)), np.zeros((T, n))
    for t in range(T):
        predict(x, P, dt, accel)
        x_pred[t], P_pred[t] = x, P
        if t % 17 != 3:  # now and then no marker is seen
            jac = rng.normal(size=(9, n))
            _, gain_C[t], gain_g[t] = update(x, P, jac, rng.normal(0, 0.01, 9), r2)
        if t % 11 == 5:  # the filter clamps an angle at a limit and stops its velocity
            x[1], x[n + 1] = 0.2, 0.0
        x_filt[t], P_filt[t] = x, P
    F = np.block([[np.eye(n), dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    q = np.diag(accel)
    Q = np.block([[q * dt**4 / 4, q * dt**3 / 2], [q * dt**3 / 2, q * dt**2]])
    reference_x, _, _, _ = rts_smoother(x_filt, P_filt, [F] * T, [Q] * T)
    unbounded = np.full(2 * n, np.inf)
    ours_x = smooth(x_filt, x_pred, P_pred, gain_C, gain_g, dt, -unbounded, unbounded)
    np.testing.assert_allclose(ours_x, reference_x, rtol=0, atol=1e-9)
    assert np.abs(ours_x - x_filt).max() > 1e-3  # smoothing did change the states


def test_calibration_recovers_a_known_hand(model):
    """Data made by the fitter's own model with other bones and offsets: calibration finds them."""
    rng = np.random.default_rng(3)
    true_geometry = HandGeometry.from_vector(HandGeometry.nominal(0.20).to_vector() * rng.uniform(0.97, 1.03, 49))
    layout = model.layout
    truth = HandModel(
        true_geometry, layout, layout.offsets + rng.normal(0, 0.0015, layout.offsets.shape), np.zeros_like(model.sta)
    )
    postures = np.array([_random_posture(rng) * np.r_[np.ones(6), np.full(26, 0.6)] for _ in range(16)])
    reference = np.zeros((4, 32))
    reference[:, :6] = postures[:4, :6]
    data = truth.points(np.r_[postures, reference])
    data += rng.normal(0, 0.0002, data.shape)
    start = HandModel.create(layout, HandGeometry.nominal(0.185))
    cal = calibrate(
        start,
        data,
        np.arange(16),
        np.arange(32),
        np.zeros(32),
        settings=CalibrationSettings(soft_tissue=False, max_nfev=60),
        reference=np.arange(16, 20),
    )
    assert cal.residual_rms_m < 0.0005
    # Bones with a marker beyond them are identifiable; a distal phalanx (no marker past its tip) is not.
    observable = [s for s in LENGTH_SEGMENTS if not s.endswith("distal")]
    lengths = np.array([cal.geometry.lengths[s] for s in observable])
    true_lengths = np.array([true_geometry.lengths[s] for s in observable])
    nominal = np.array([HandGeometry.nominal(0.185).lengths[s] for s in observable])
    assert np.abs(lengths - true_lengths).mean() < 0.3 * np.abs(nominal - true_lengths).mean()
    assert np.abs(lengths - true_lengths).max() < 0.002


def test_unknown_segment_in_a_layout_is_a_config_error(tmp_path, runner):
    path = tmp_path / "layout.yaml"
    path.write_text("markers:\n  - {name: a, segment: index_proximl, offset: [0, 0, 0.01]}\n")
    with pytest.raises(ConfigError) as info:
        load_layout(path)
    assert info.value.one_line() == (
        f"{path}: markers[0]: unknown segment 'index_proximl' (hint: did you mean 'index_proximal'?)"
    )


def _fit_lab(root, executor: str) -> dict:
    from typer.testing import CliRunner

    config = root / "fit.yaml"
    config.write_text(
        lab_mocap_fit_config(
            root, run_dir=root / "run", objects=4, seed=1, fit=f"{{calibration: {{frames: 30}}, executor: {executor}}}"
        )
    )
    result = CliRunner().invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    names = ("joint_angles", "residuals", "calibration")
    return {name: read_table(root / "run" / "fit" / f"{name}.parquet") for name in names}


@pytest.fixture(scope="module")
def lab_fits(tmp_path_factory):
    """The small lab recording fitted with two joblib processes."""
    root = tmp_path_factory.mktemp("fit")
    results = {"joblib": _fit_lab(root, "{kind: joblib, workers: 2}"), "root": root}
    results["truth"] = read_table(root / "data" / "mocap" / "truth_angles.parquet")
    return results


def test_lab_fit_accuracy_and_outputs(lab_fits):
    fitted = lab_fits["joblib"]
    angles = fitted["joint_angles"]
    assert len(angles) == 4 * 5760  # the reference trial is used for calibration, not fitted
    errors = angle_errors_deg(angles, lab_fits["truth"])
    # Measured: 3.42 deg over the 24 inner-hand joints on these 4 grasps and 30 calibration frames, the index
    # DIP worst (12 deg): four grasp types do not tell the DIP angles from the soft-tissue terms of the
    # middle-phalanx markers (without the soft-tissue model: 6.46 deg). The default lab, 2 x 2 x 57 grasps
    # and 90 frames: 1.83 deg against the fit's bar of 2 (make bench).
    assert rmse_deg(errors) < 3.6
    residuals = fitted["residuals"].drop(columns=["subject", "session", "trial", "frame", "time_s"]).to_numpy()
    assert np.sqrt(np.nanmean(residuals**2)) < 0.0015  # <= 1.5 mm RMS
    lower, upper = human_tree().bounds()
    from graspflow.hand.joints import GABICCINI26

    values = angles[list(GABICCINI26)].to_numpy()
    assert np.all(values >= lower[human_tree().index(GABICCINI26)] - 1e-9) and np.all(
        values <= upper[human_tree().index(GABICCINI26)] + 1e-9
    )
    assert (angles[[f"{j}_sd" for j in GABICCINI26]].to_numpy() > 0).all()
    calibration = fitted["calibration"]
    assert calibration.loc[calibration["parameter"] == "residual_rms", "value"].iloc[0] < 0.0012
    import mujoco

    root = lab_fits["root"] / "run" / "fit"
    assert mujoco.MjModel.from_xml_path(str(root / "models" / "S1.xml")).nq == 32  # the calibrated hand for MuJoCo
    assert (root / "figures" / "residual_per_marker.png").stat().st_size > 5000


def test_dask_executor_gives_the_joblib_result(lab_fits):
    """The same fit spread over a Dask LocalCluster (a real scheduler and worker) matches joblib's."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        dask = _fit_lab(lab_fits["root"], f"{{kind: dask, address: '{cluster.scheduler_address}'}}")
    np.testing.assert_allclose(
        dask["joint_angles"].drop(columns=["subject"]).to_numpy(float),
        lab_fits["joblib"]["joint_angles"].drop(columns=["subject"]).to_numpy(float),
        rtol=0,
        atol=1e-12,
        equal_nan=True,
    )


def test_static_keypoint_fit_on_lab_contactpose(tmp_path, runner):
    config = tmp_path / "cp.yaml"
    config.write_text(f"""
run_dir: {tmp_path}/run
seed: 2
lab:
  out_dir: {tmp_path}/data
  mocap: null
  contactpose: {{participants: 2, objects: 8}}
  icub: null
  cups: null
ingest:
  sources:
    - {{kind: contactpose, path: {tmp_path}/data/contactpose}}
fit: {{}}
""")
    result = runner.invoke(app, ["run", str(config), "-q"])
    assert result.exit_code == 0, result.output
    angles = read_table(tmp_path / "run" / "fit" / "keypoint_angles.parquet")
    trials = read_table(tmp_path / "run" / "ingest" / "trials.parquet")
    truth = read_table(tmp_path / "data" / "contactpose" / "truth_angles.parquet")
    truth["subject"] = truth["participant"].astype(str)
    joined = angles.merge(
        trials[["subject", "session", "trial", "object", "intent"]], on=["subject", "session", "trial"]
    )
    joined = joined.merge(truth, on=["subject", "object", "intent", "hand"], suffixes=("", "_true"))
    from graspflow.hand.joints import CONTACTPOSE23

    assert len(joined) == len(truth) == len(angles)
    errors = np.rad2deg(
        joined[list(CONTACTPOSE23)].to_numpy() - joined[[f"{j}_true" for j in CONTACTPOSE23]].to_numpy()
    )
    # Keypoints carry 2 mm noise on bones of 2-5 cm: measured 8 deg RMS, 2.8 mm keypoint residual.
    assert np.sqrt(np.mean(errors**2)) < 10.0
    assert np.sqrt(np.mean(angles["residual_rms_m"] ** 2)) < 0.0035
    # The keypoint fits go through the fit's executor: a Dask scheduler gives the stage's result (to 1e-6 rad:
    # the fits stop at a relative cost change of 1e-6, and the stage's joblib workers run one BLAS thread).
    from distributed import LocalCluster

    from graspflow.config.executors import DaskExecutor
    from graspflow.fit.static import fit_keypoints

    keypoints = read_table(tmp_path / "run" / "ingest" / "keypoints.parquet")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        on_dask = fit_keypoints(keypoints, executor=DaskExecutor(kind="dask", address=cluster.scheduler_address))
    np.testing.assert_allclose(
        on_dask.tables["keypoint_angles"].frame[list(CONTACTPOSE23)].to_numpy(),
        angles[list(CONTACTPOSE23)].to_numpy(),
        rtol=0,
        atol=1e-6,
    )


def _model_recording(model, n_frames, rate_hz, seed=0):
    """Markers made by the model itself along a smooth movement, with 0.5 mm noise and 3 % gaps."""
    rng = np.random.default_rng(seed)
    lower, upper = human_tree().bounds()
    t = np.arange(n_frames)[:, None] / rate_hz
    q = np.zeros((n_frames, 32))
    q[:, 6:] = (lower[6:] + upper[6:]) / 2 + (upper[6:] - lower[6:]) / 4 * np.sin(
        2 * np.pi * rng.uniform(0.3, 0.8, 26) * t + rng.uniform(0, 6, 26)
    )
    q[:, 2] = 0.1
    points = model.points(q) + rng.normal(0, 0.0005, (n_frames, len(model.layout.points), 3))
    points[rng.random(points.shape[:2]) < 0.03] = np.nan
    return q, points


def test_ekf_and_ukf_track_a_known_movement():
    from graspflow.fit.config import FilterConfig
    from graspflow.fit.tracking import fit_trial
    from graspflow.fit.ukf import fit_trial_ukf

    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    truth, points = _model_recording(model, 400, 480.0)
    settings = FilterConfig(smoother=False)
    ekf_fit = fit_trial(model, points, 480.0, np.arange(32), np.zeros(32), settings)
    ukf_fit = fit_trial_ukf(model, points, 480.0, np.arange(32), np.zeros(32), settings)
    for fit in (ekf_fit, ukf_fit):
        error = np.rad2deg(fit.q[40:, 8:] - truth[40:, 8:])  # after the start-up transient
        assert np.sqrt(np.mean(error**2)) < 2.0
        assert np.sqrt(np.nanmean(fit.residual_m**2)) < 0.0009
    assert np.rad2deg(np.abs(ekf_fit.q[40:] - ukf_fit.q[40:])[:, 6:]).max() < 3.0

    def error(fit):
        return np.sqrt(np.mean(np.rad2deg(fit.q[40:, 8:] - truth[40:, 8:]) ** 2))

    smoothing = FilterConfig(smoother=True)
    ekf_smoothed = fit_trial(model, points, 480.0, np.arange(32), np.zeros(32), smoothing)
    ukf_smoothed = fit_trial_ukf(model, points, 480.0, np.arange(32), np.zeros(32), smoothing)
    # The RTS smoother uses the future too; the EKF's adjoint form and filterpy's unscented one agree.
    assert error(ekf_smoothed) < 0.9 * error(ekf_fit) and error(ukf_smoothed) < 0.9 * error(ukf_fit)
    assert np.rad2deg(np.abs(ekf_smoothed.q[40:] - ukf_smoothed.q[40:])[:, 6:]).max() < 3.0


def test_divergence_restarts_the_filter_from_a_static_fit():
    from graspflow.fit.config import FilterConfig
    from graspflow.fit.tracking import fit_trial

    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    _, points = _model_recording(model, 300, 480.0, seed=4)
    points[150:] += np.array([0.3, 0.0, 0.0])  # the whole hand jumps 30 cm: a re-zeroed capture system
    fit = fit_trial(model, points, 480.0, np.arange(32), np.zeros(32), FilterConfig(smoother=False, gate=25.0))
    assert fit.reinitialised_at and 150 <= fit.reinitialised_at[0] <= 165
    assert np.sqrt(np.nanmean(fit.residual_m[200:] ** 2)) < 0.001  # back on track after the restart


def test_mjcf_export_reproduces_the_kinematics():
    import mujoco

    from graspflow.hand.mjcf import to_mjcf

    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    mj = mujoco.MjModel.from_xml_string(to_mjcf(model))
    data = mujoco.MjData(mj)
    assert mj.nq == 32 and mj.ngeom == 19  # forearm, palm, 2 metacarpals, 15 phalanges and thumb bones
    rng = np.random.default_rng(5)
    parent, kind, axis, fixed, *_ = model.arrays()
    from graspflow.hand.kinematics import joint_frames

    for _ in range(3):
        q = _random_posture(rng)
        for k, name in enumerate(human_tree().joints):
            data.qpos[mj.jnt_qposadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q[k]
        mujoco.mj_kinematics(mj, data)
        rot, pos = np.empty((32, 3, 3)), np.empty((32, 3))
        joint_frames(q, parent, kind, axis, fixed, rot, pos)
        for k, name in enumerate(human_tree().joints):
            b = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, name)
            np.testing.assert_allclose(data.xpos[b], pos[k], atol=1e-9)
            np.testing.assert_allclose(data.xmat[b].reshape(3, 3), rot[k], atol=1e-9)


def test_the_dip_pip_coupling_prior_holds_a_dip_whose_marker_is_hidden():
    """With the index nail marker hidden for good, the DIP is unobserved: without a prior it stays where it
    started; the coupling prior makes it follow ratio x PIP, as the movement was made."""
    from graspflow.fit.config import CouplingPrior, FilterConfig
    from graspflow.fit.tracking import fit_trial

    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    tree = model.tree
    dip, pip = tree.index(["index_dip_flex", "index_pip_flex"])
    t = np.arange(480) / 480.0
    q = np.zeros((len(t), len(tree)))
    q[:, 2] = 0.1
    q[:, pip] = np.deg2rad(10 + 60 * np.sin(np.pi * t) ** 2)
    q[:, dip] = 0.5 * q[:, pip]
    points = model.points(q) + np.random.default_rng(3).normal(0, 0.0005, (len(t), len(layout.points), 3))
    points[:, layout.points.index("index_nail")] = np.nan
    free = tree.free_except(())
    plain = fit_trial(model, points, 480.0, free, np.zeros(len(tree)), FilterConfig())
    prior = FilterConfig(dip_pip_coupling=CouplingPrior(ratio=0.5, sd_deg=2.0, digits=["index"]))
    coupled = fit_trial(model, points, 480.0, free, np.zeros(len(tree)), prior)

    def dip_error(fit):
        return np.sqrt(np.mean(np.rad2deg(fit.q[:, dip] - q[:, dip]) ** 2))

    assert dip_error(plain) > 8.0  # measured 23 deg: nothing tells the filter where the DIP went
    assert dip_error(coupled) < 2.0  # measured 0.6 deg
    pip_error = np.sqrt(np.mean(np.rad2deg(coupled.q[:, pip] - q[:, pip]) ** 2))
    assert pip_error < 1.5  # the prior does not drag the observed PIP


def test_calibration_frames_may_miss_a_few_markers_but_never_a_rigid_one():
    from graspflow.fit.frame_selection import select_calibration_frames

    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    _, points = _model_recording(model, 300, 480.0, seed=4)
    points = points.copy()
    rigid = np.array(layout.rigid_root)
    points[:, ~rigid] = np.where(np.isnan(points[:, ~rigid]), 0.0, points[:, ~rigid])  # all seen, then:
    points[::2, layout.points.index("index_nail")] = np.nan  # half the frames miss one fingertip
    points[::3, layout.points.index("palm_index_base")] = np.nan  # a third miss a rigid palm marker
    points[1::6, [layout.points.index(m) for m in ("little_nail", "ring_nail")]] = np.nan
    rng = np.random.default_rng(0)
    strict = select_calibration_frames(model, points, 20, rng)
    assert np.isfinite(points[strict]).all()
    loose = select_calibration_frames(model, points, 60, rng, max_hidden=1)
    seen = np.isfinite(points[loose]).all(axis=2)
    assert seen[:, rigid].all() and (~seen).sum(axis=1).max() == 1
    with pytest.raises(ValueError, match=r"only \d+ frames see enough markers \(at most 0 hidden\)"):
        select_calibration_frames(model, points, 200, rng)
