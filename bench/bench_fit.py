"""Fit figures: EKF throughput against filterpy's ExtendedKalmanFilter on the same model."""

from __future__ import annotations

import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from bench.harness import Figure, benchmark, figure
from graspflow.fit.config import FilterConfig
from graspflow.fit.evaluate import angle_errors_deg, rmse_deg
from graspflow.fit.tracking import fit_trial
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.hand.model import HandModel
from graspflow.io.artifacts import read_table
from graspflow.io.layouts import load_layout


def _recording(model: HandModel, n_frames: int, rate_hz: float, seed: int = 0) -> np.ndarray:
    """Markers of a smooth random movement of the model itself, 0.5 mm noise, 3 % of samples missing."""
    rng = np.random.default_rng(seed)
    lower, upper = model.tree.bounds()
    t = np.arange(n_frames)[:, None] / rate_hz
    bounded = np.isfinite(lower) & np.isfinite(upper)
    mid = np.where(bounded, (np.where(bounded, lower, 0) + np.where(bounded, upper, 0)) / 2, 0.0)
    span = np.where(bounded, (np.where(bounded, upper, 0) - np.where(bounded, lower, 0)) / 3, 0.05)
    q = mid + span * np.sin(2 * np.pi * rng.uniform(0.2, 0.8, 32) * t + rng.uniform(0, 6, 32))
    q[:, :3] = 0.02 * np.sin(t)
    points = model.points(q) + rng.normal(0, 0.0005, (n_frames, len(model.layout.points), 3))
    points[rng.random(points.shape[:2]) < 0.03] = np.nan
    return points


@benchmark
def fit_ekf_throughput() -> list[Figure]:
    layout, _ = load_layout("lab27")
    layout = layout.select(list(layout.points)[:25])  # 25 markers: a full hand marker set
    model = HandModel.create(layout)
    rate = 480.0
    positions = _recording(model, 20_000, rate)
    settings = FilterConfig(smoother=False)
    free, locked = np.arange(32), np.zeros(32)
    fit_trial(model, positions[:500], rate, free, locked, settings)  # compile / warm the caches
    start = time.perf_counter()
    fit_trial(model, positions, rate, free, locked, settings)
    ours = len(positions) / (time.perf_counter() - start)

    # filterpy driven frame by frame with the same model, noise and analytic Jacobian.
    arrays = model.arrays()
    n, dt, frames = 32, 1 / rate, 1000
    ekf = ExtendedKalmanFilter(dim_x=2 * n, dim_z=3 * len(layout.points))
    ekf.x = np.zeros(2 * n)
    ekf.P = np.eye(2 * n) * 0.01
    ekf.F = np.block([[np.eye(n), dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    q = np.diag(settings.accel_variance(np.arange(n)))
    ekf.Q = np.block([[q * dt**4 / 4, q * dt**3 / 2], [q * dt**3 / 2, q * dt**2]])
    start = time.perf_counter()
    for k in range(frames):
        seen = np.isfinite(positions[k]).all(axis=1)
        rows = np.repeat(seen, 3)
        ekf.predict()
        ekf.update(
            positions[k][seen].ravel(),
            lambda s, rows=rows: np.c_[model.points_and_jacobian(s[:n], arrays)[1][rows], np.zeros((rows.sum(), n))],
            lambda s, seen=seen: model.points_and_jacobian(s[:n], arrays)[0][seen].ravel(),
            R=np.eye(int(rows.sum())) * settings.marker_sd_m**2,
        )
    baseline = frames / (time.perf_counter() - start)
    return [
        figure(
            "fit_ekf_frames_per_s",
            ours,
            "frames/s",
            higher_is_better=True,
            baseline="filterpy 2.0.0 ExtendedKalmanFilter, same model and analytic Jacobian, frame by frame",
            baseline_value=baseline,
            notes="gabiccini26 + 6 pose DoF, 25 markers, 480 Hz, one core, no smoother",
        )
    ]


@benchmark
def fit_lab_mocap() -> list[Figure]:
    """The whole default virtual-lab mocap (2 subjects x 2 sessions x 57 grasps at 480 Hz) through grasp-fit."""
    from bench.harness import default_config
    from graspflow.fit.run import fit_markers
    from graspflow.ingest.build import ingest

    config = default_config()
    sources = [s for s in config.ingest.sources if s.kind == "c3d"]
    tables = ingest(config.ingest.model_copy(update={"sources": sources})).tables
    markers, trials = tables["markers"].frame, tables["trials"].frame
    start = time.perf_counter()
    result = fit_markers(markers, trials, config.fit, config.seed)
    seconds = time.perf_counter() - start
    frames = len(result.tables["joint_angles"].frame)
    # Baseline: filterpy's EKF at its measured single-core rate over the same frames (no calibration).
    filterpy_fps = next(f for f in fit_ekf_throughput() if f.name == "fit_ekf_frames_per_s").baseline_value
    # Accuracy against the lab's truth; baseline: the same fit without the smoother and the soft-tissue model.
    truth = read_table(config.lab.out_dir / "mocap" / "truth_angles.parquet")
    plain = config.fit.model_copy(
        update={
            "filter": config.fit.filter.model_copy(update={"smoother": False}),
            "calibration": config.fit.calibration.model_copy(update={"soft_tissue": False}),
        }
    )
    ours = angle_errors_deg(result.tables["joint_angles"].frame, truth)
    ablated = angle_errors_deg(fit_markers(markers, trials, plain, config.seed).tables["joint_angles"].frame, truth)
    per_joint = {j: float(np.sqrt(np.mean(ours[j] ** 2))) for j in INNER_HAND_JOINTS}
    worst = max(per_joint, key=per_joint.get)
    subjects = ", ".join(f"{s} {rmse_deg(ours[ours.subject == s]):.2f}" for s in sorted(ours.subject.unique()))
    return [
        *_downstream_figures(result.tables["joint_angles"].frame, truth, trials, config),
        figure(
            "fit_lab_rmse_deg",
            rmse_deg(ours),
            "deg",
            higher_is_better=False,
            baseline="the same fit without the smoother and the soft-tissue model",
            baseline_value=rmse_deg(ablated),
            notes=f"24 inner-hand joints, all {len(ours)} frames against the lab's truth; per subject: {subjects}",
            bar=2.0,
        ),
        figure(
            "fit_lab_rmse_worst_joint_deg",
            per_joint[worst],
            "deg",
            higher_is_better=False,
            baseline="the same joint without the smoother and the soft-tissue model",
            baseline_value=float(np.sqrt(np.mean(ablated[worst] ** 2))),
            notes=f"{worst}; next: "
            + ", ".join(f"{j} {v:.2f}" for j, v in sorted(per_joint.items(), key=lambda kv: -kv[1])[1:5]),
            bar=4.0,
        ),
        figure(
            "fit_lab_mocap_seconds",
            seconds,
            "s",
            higher_is_better=False,
            baseline="filterpy EKF at its measured rate over the same frames, one core, filter only",
            baseline_value=frames / filterpy_fps,
            notes=f"{frames} frames, calibration of 2 subjects included, {config.fit.executor.kind} "
            f"with {getattr(config.fit.executor, 'workers', '?')} workers",
            bar=180.0,
        ),
    ]


def _downstream_figures(fitted, truth, trials, config) -> list[Figure]:
    """What the fit's accuracy does to the stages after it: the taxonomy's scores on the fitted angles
    (baseline: the same on the true angles) and the PCA-5 synergies' largest principal angle between
    fitted and true final postures (a change in any stage that degrades another shows here)."""
    from scipy.linalg import subspace_angles
    from sklearn.decomposition import PCA

    from graspflow.decompose.run import select_postures
    from graspflow.taxonomy.references import load_references
    from graspflow.taxonomy.run import build_taxonomy

    types = read_table(config.lab.out_dir / "mocap" / "grasp_types.parquet")
    families = dict(zip(types["grasp_type"], types["dimension"].astype(int), strict=True))
    references = load_references(config.taxonomy.references)
    true_angles = truth[fitted.columns.intersection(truth.columns)]

    def scores(angles):
        result = build_taxonomy(angles, trials, config.taxonomy, references, family_dimensions=families)
        table = result.tables["scores"].frame
        return table[table.method == "multiple_eigenspaces"].mean(numeric_only=True)

    ours, truths = scores(fitted), scores(true_angles)
    figures = [
        figure(
            f"taxonomy_lab_{name}",
            float(ours[name]),
            "",
            higher_is_better=True,
            baseline="Multiple Eigenspaces on the lab's true angles (same postures, same settings)",
            baseline_value=float(truths[name]),
            notes="mean over the lab's 2 subjects, EKF-fitted angles of the default lab",
            bar=bar,
        )
        for name, bar in (("homogeneity", 0.9), ("completeness", 0.7), ("dimension_match", 0.8))
    ]
    fitted_postures, _, _ = select_postures(fitted, trials, config.decompose)
    true_postures, _, _ = select_postures(true_angles, trials, config.decompose)
    fitted_pcs = PCA(5).fit(fitted_postures).components_.T
    true_pcs = PCA(5).fit(true_postures).components_.T
    angles = np.sort(np.rad2deg(subspace_angles(fitted_pcs, true_pcs)))
    angle = float(angles[-1])
    figures.append(
        figure(
            "decompose_lab_pca5_principal_angle_deg",
            angle,
            "deg",
            higher_is_better=False,
            baseline="90 deg: subspaces with nothing in common",
            baseline_value=90.0,
            notes="largest principal angle between the first 5 PCs of the fitted and the true final postures; "
            "all five: " + ", ".join(f"{a:.1f}" for a in angles),
        )
    )
    return figures


@benchmark
def fit_real_recordings() -> list[Figure]:
    """The fit on the real recordings beside the lab figures: the DFKI Qualisys hand (13 markers, no reference
    frames) and the shared ContactPose grasps, as the real-recordings tests fit them. Skipped without them."""
    import os
    from pathlib import Path

    from graspflow.fit.config import FitConfig
    from graspflow.fit.run import fit_markers
    from graspflow.fit.static import fit_keypoints
    from graspflow.ingest.build import ingest
    from graspflow.ingest.config import IngestConfig

    repo = Path(__file__).resolve().parents[1]
    data = Path(os.environ.get("GRASPFLOW_SHARED", repo.parent / "shared")) / "data"
    if not data.is_dir():
        print(f"fit_real_recordings: skipped, no real recordings at {data}")
        return []
    hand = list(load_layout("dfki_qualisys13")[0].points)  # the recording's 13 hand markers, as the tests use
    qualisys = data / "dfki_qualisys" / "recording.tsv"
    sources = IngestConfig.model_validate(
        {
            "sources": [
                {"kind": "qualisys_tsv", "path": str(qualisys), "subject": "dfki", "markers": hand},
                {"kind": "contactpose", "path": str(data / "contactpose")},
            ]
        }
    )
    tables = {name: table.frame for name, table in ingest(sources).tables.items()}
    markers = tables["markers"]
    config = FitConfig.model_validate(
        {
            "layout": "dfki_qualisys13",
            "reference_label": None,
            "calibration": {"frames": 40, "offset_prior_mm": [10, 3, 3]},
            "executor": {"kind": "joblib", "workers": 1},
        }
    )
    result = fit_markers(markers, tables["trials"], config, seed=0)
    residuals = result.tables["residuals"].frame
    names = [c for c in residuals.columns if c not in ("subject", "session", "trial", "frame", "time_s")]
    rms_mm = {m: float(np.sqrt(np.nanmean(residuals[m].to_numpy(float) ** 2)) * 1000) for m in names}
    worst = max(rms_mm, key=rms_mm.get)
    hands = fit_keypoints(tables["keypoints"]).tables["keypoint_angles"].frame["residual_rms_m"] * 1000
    return [
        figure(
            "fit_qualisys_worst_marker_mm",
            rms_mm[worst],
            "mm",
            higher_is_better=False,
            baseline="the bar",
            baseline_value=3.0,
            notes=f"{worst}; mean over the {len(names)} markers {np.mean(list(rms_mm.values())):.2f} mm; "
            + ", ".join(f"{m} {v:.2f}" for m, v in sorted(rms_mm.items(), key=lambda kv: -kv[1])[:4]),
            bar=3.0,
        ),
        figure(
            "fit_contactpose_worst_hand_mm",
            float(hands.max()),
            "mm",
            higher_is_better=False,
            baseline="the bar",
            baseline_value=5.0,
            notes=f"keypoint residual RMS of the worst of {len(hands)} hands; mean {hands.mean():.2f} mm",
            bar=5.0,
        ),
    ]
