"""Fit marker recordings: calibrate each subject, then run the EKF over every trial, in parallel.

Returns the tables of the fit stage (``joint_angles``, ``residuals``, ``calibration``); reading and
writing them is the stage's business.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from graspflow.config.executors import map_jobs
from graspflow.errors import ConfigError, InputError
from graspflow.fit.calibration import Calibration, calibrate
from graspflow.fit.config import FitConfig
from graspflow.fit.frame_selection import choose_frames, static_posture
from graspflow.fit.tracking import TrialFit, fit_trial
from graspflow.hand.joints import GABICCINI26
from graspflow.hand.model import HandModel, KinematicTree, PointLayout, human_tree
from graspflow.io.artifacts import Column, Table
from graspflow.io.layouts import load_layout

IDENTITY = ["subject", "session", "trial"]


FIT_TABLES = ("joint_angles", "residuals", "calibration")


MODELS_FOLDER = "models"  # the fit's folder of calibrated hands as MJCF, <subject>.xml


@dataclass
class FitResult:
    tables: dict[str, Table]
    summary: list[str]
    models: dict[str, HandModel]  # calibrated model per subject


def _layout_for(config: FitConfig, marker_names: list[str]) -> tuple[PointLayout, str]:
    layout, root = load_layout(config.layout)
    missing = [m for m in layout.points if m not in marker_names]
    used = [m for m in layout.points if m in marker_names]
    if len(used) < 6:
        raise ConfigError(
            f"fit.layout {config.layout}: only {len(used)} of its markers are in the recording "
            f"(missing {', '.join(missing[:5])})",
            hint="choose the layout that matches the recording's markers",
        )
    return layout.select(used), root


def _free_joints(tree: KinematicTree, root: str) -> tuple[np.ndarray, np.ndarray]:
    """Free joints (tree indices) and the values of locked ones: without forearm markers, no wrist."""
    locked = ("wrist_flex", "wrist_dev") if root == "palm" else ()
    return tree.free_except(locked), np.zeros(len(tree))


def _positions(markers: pd.DataFrame, names: list[str]) -> np.ndarray:
    columns = [f"{m}_{a}" for m in names for a in "xyz"]
    return markers[columns].to_numpy(np.float64).reshape(len(markers), len(names), 3)


def _fit_one(model: HandModel, positions: np.ndarray, rate: float, free, q_locked, settings) -> TrialFit:
    if settings.method == "ukf":
        from graspflow.fit.ukf import fit_trial_ukf

        return fit_trial_ukf(model, positions, rate, free, q_locked, settings)
    return fit_trial(model, positions, rate, free, q_locked, settings)


def _calibrate(base, data, n_frames, free, rest, settings, subject, postures, used) -> Calibration:
    """One subject's calibration on ``data`` (its first ``n_frames`` moving frames, then its reference
    frames); ``used`` maps them back to the subject's frame indices."""
    frames, reference = np.arange(n_frames), np.arange(n_frames, len(data))
    # One BLAS thread wherever it runs (a joblib worker has one, the main process or a threaded Dask worker
    # would have all): the result then does not depend on the executor, and the solver's many small
    # products are faster on one thread than shared among threads.
    with threadpool_limits(1, user_api="blas"):
        calibration = calibrate(
            base, data, frames, free, rest, settings=settings, reference=reference, subject=subject, postures=postures
        )
    calibration.frames = used[calibration.frames]
    return calibration


def fit_markers(
    markers: pd.DataFrame,
    trials: pd.DataFrame,
    config: FitConfig,
    seed: int,
    progress: Callable[[Iterator], Iterator] = lambda items: items,
) -> FitResult:
    """Calibrate per subject and identify every trial's movement with the EKF."""
    marker_names = [c[:-2] for c in markers.columns if c.endswith("_x")]
    layout, root = _layout_for(config, marker_names)
    tree = human_tree()
    free, q_locked = _free_joints(tree, root)
    rest = q_locked.copy()
    settings = config.filter
    trial_rows = trials.set_index(IDENTITY).sort_index()
    rng = np.random.default_rng(seed)

    def solve_postures(jobs):  # the frame selection's static IK, on the fit's workers
        return map_jobs(config.executor, static_posture, jobs)

    # Each subject's calibration frames, in turn (the selections draw from one generator; their static IK
    # runs on the workers), then the subjects' calibrations, one per worker.
    subjects, calibration_jobs, reference_trials, counts = [], [], {}, {}
    for subject, subject_markers in markers.groupby("subject", sort=False):
        base = HandModel.create(layout)
        positions = _positions(subject_markers, list(layout.points))
        labels = trial_rows.loc[subject, "label"] if "label" in trial_rows else None
        subjects.append(subject)
        reference_trials[subject] = set()
        if config.reference_label is not None and labels is not None:
            reference_trials[subject] = {k for k, v in labels.items() if v == config.reference_label}
        keyed = pd.MultiIndex.from_frame(subject_markers[["session", "trial"]])
        is_reference = (
            keyed.isin(list(reference_trials[subject]))
            if reference_trials[subject]
            else np.zeros(len(keyed), dtype=bool)
        )
        moving = np.flatnonzero(~is_reference)
        try:
            chosen, postures = choose_frames(
                base, positions[moving], config.calibration, rng, free, rest, solve_postures=solve_postures
            )
        except ValueError as exc:
            raise InputError(f"subject {subject}: {exc}") from exc
        frames = moving[chosen]
        reference = np.flatnonzero(is_reference)
        reference = reference[np.isfinite(positions[reference]).all(axis=(1, 2))][:: max(1, len(reference) // 10)][:10]
        counts[subject] = len(frames), len(reference)
        used = np.r_[frames, reference]  # a worker gets these frames only, not the subject's whole recording
        calibration_jobs.append(
            (base, positions[used], len(frames), free, rest, config.calibration, str(subject), postures, used)
        )
    calibrations = dict(zip(subjects, map_jobs(config.executor, _calibrate, calibration_jobs), strict=True))

    summary, models = [], {}
    jobs, keys, fits = [], [], []
    for subject, subject_markers in markers.groupby("subject", sort=False):
        calibration = calibrations[subject]
        model = models[subject] = calibration.apply(HandModel.create(layout))
        # Built again rather than kept from the selection: one subject's marker array at a time.
        positions = _positions(subject_markers, list(layout.points))
        summary.append(
            f"{subject}: calibrated on {counts[subject][0]} frames + {counts[subject][1]} reference frames, "
            f"marker residual {calibration.residual_rms_m * 1000:.2f} mm RMS"
        )
        grouped = subject_markers.groupby(["session", "trial"], sort=False)
        for (session, trial), rows in grouped:
            if (session, trial) in reference_trials[subject]:
                continue
            if config.max_trials is not None and sum(k[0] == subject for k in keys) >= config.max_trials:
                break
            rate = float(trial_rows.loc[(subject, session, trial), "rate_hz"])
            index = grouped.indices[(session, trial)]  # the group's positions in subject_markers, ascending
            jobs.append((model, positions[index], rate, free, q_locked, settings))
            # Keep only what the tables need: a group's full rows would copy every marker column.
            keys.append((subject, session, trial, rows[["frame", "time_s"]].copy()))
        # One subject at a time, so only its trials' marker arrays are held at once.
        fits += map_jobs(config.executor, _fit_one, jobs, progress)
        jobs = []
    if not fits:
        raise InputError("no trials to fit (all are reference trials?)")
    return FitResult(_tables(tree, layout, keys, fits, calibrations), summary + _fit_summary(fits), models)


def _fit_summary(fits: list[TrialFit]) -> list[str]:
    frames = sum(len(f.q) for f in fits)
    flagged = sum(int(f.pose_unobserved.sum()) for f in fits)
    restarts = sum(len(f.reinitialised_at) for f in fits)
    residual = np.sqrt(np.nanmean(np.concatenate([f.residual_m.ravel() for f in fits]) ** 2))
    return [
        f"{len(fits)} trials, {frames} frames: marker residual {residual * 1000:.2f} mm RMS; "
        f"{flagged} frames flagged (too few palm markers for the pose); {restarts} filter re-initialisations"
    ]


def _tables(tree: KinematicTree, layout, keys, fits, calibrations) -> dict[str, Table]:
    joints = tree.index(GABICCINI26)
    angle_parts, residual_parts = [], []
    for (subject, session, trial, rows), fit in zip(keys, fits, strict=True):
        ids = {
            "subject": subject,
            "session": np.int64(session),
            "trial": np.int64(trial),
            "frame": rows["frame"].to_numpy(),
            "time_s": rows["time_s"].to_numpy(),
        }
        angles = pd.DataFrame(
            {
                **ids,
                **{j: fit.q[:, k] for j, k in zip(GABICCINI26, joints, strict=True)},
                **{f"{j}_sd": fit.q_sd[:, k] for j, k in zip(GABICCINI26, joints, strict=True)},
                "pose_unobserved": fit.pose_unobserved,
                "restarted": np.isin(np.arange(len(fit.q)), fit.reinitialised_at),
                "nis": fit.nis,
            }
        )
        angle_parts.append(angles)
        residual_parts.append(
            pd.DataFrame({**ids, **{m: fit.residual_m[:, p].astype(np.float32) for p, m in enumerate(layout.points)}})
        )
    angles = pd.concat(angle_parts, ignore_index=True)
    residuals = pd.concat(residual_parts, ignore_index=True)
    calibration_rows = []
    for subject, cal in calibrations.items():
        for segment, length in cal.geometry.lengths.items():
            calibration_rows.append((subject, f"length.{segment}", length, "m"))
        for p, name in enumerate(layout.points):
            for a, axis in enumerate("xyz"):
                calibration_rows.append((subject, f"offset.{name}.{axis}", cal.offsets[p, a], "m"))
            if layout.sta_joints[p]:
                for c in range(4):
                    calibration_rows.append((subject, f"soft_tissue.{name}.c{c}", cal.sta[p, c], "m/rad^k"))
            calibration_rows.append((subject, f"residual_rms.{name}", cal.per_marker_rms_m[p], "m"))
        calibration_rows.append((subject, "residual_rms", cal.residual_rms_m, "m"))
    calibration = pd.DataFrame(calibration_rows, columns=["subject", "parameter", "value", "unit"])
    angle_columns = {j: Column("rad", "fitted joint angle") for j in GABICCINI26}
    angle_columns |= {
        f"{j}_sd": Column(
            "rad", "posterior standard deviation (under the EKF smoother: the forward filter's, an upper bound)"
        )
        for j in GABICCINI26
    }
    angle_columns |= {
        "nis": Column("", "normalised innovation squared per coordinate (about 1 when consistent)"),
        "pose_unobserved": Column("", "too few rigid palm markers: pose from the motion model only"),
        "restarted": Column("", "the filter diverged (innovation gate) and restarted from a static fit here"),
    }
    residual_columns = {m: Column("m", "distance between measured and model marker") for m in layout.points}
    return {
        "joint_angles": Table(angles, angle_columns),
        "residuals": Table(residuals, residual_columns),
        "calibration": Table(
            calibration,
            {
                "value": Column("SI", "calibrated parameter; its SI unit is in the row's unit column"),
                "unit": Column("", "SI unit of value: m, or m/rad^k for soft-tissue coefficient k"),
            },
        ),
    }
