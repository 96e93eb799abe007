"""Figures of the fit stage: residual per marker, and joint-angle traces of one trial against time."""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.pipeline.contract import drawn_from
from graspflow.plotting import pyplot

IDENTITY = ["subject", "session", "trial", "frame", "time_s"]
TRACE_JOINTS = ["thumb_cmc_abd", "index_mcp_flex", "index_pip_flex", "middle_mcp_flex", "little_pip_flex"]


def residual_per_marker(residuals: pd.DataFrame):
    """Bar chart of each marker's RMS residual (mm), the marker-level check a mocap user looks at first."""
    plt = pyplot()

    markers = [c for c in residuals.columns if c not in IDENTITY]
    rms_mm = [float(np.sqrt(np.nanmean(residuals[m].to_numpy(np.float64) ** 2)) * 1000) for m in markers]
    fig, ax = plt.subplots(figsize=(max(6, 0.32 * len(markers)), 3.6))
    ax.bar(range(len(markers)), rms_mm, color="#4c72b0")
    ax.set_xticks(range(len(markers)), markers, rotation=75, fontsize=7)
    ax.set_ylabel("RMS residual (mm)")
    ax.set_title("Marker residuals after calibration and EKF")
    fig.tight_layout()
    return fig


def angle_traces(angles: pd.DataFrame, joints: list[str], truth: pd.DataFrame | None = None):
    """Angles (deg) of the first trial against time, with +-2 sd bands (and ground truth if given)."""
    plt = pyplot()

    first = angles[["subject", "session", "trial"]].iloc[0].to_dict()
    trial = angles[(angles[list(first)] == pd.Series(first)).all(axis=1)]
    t = trial["time_s"].to_numpy() - trial["time_s"].iloc[0]
    fig, axes = plt.subplots(len(joints), 1, figsize=(7, 1.5 * len(joints)), sharex=True)
    for ax, joint in zip(np.atleast_1d(axes), joints, strict=True):
        value = np.rad2deg(trial[joint].to_numpy())
        sd = np.rad2deg(trial[f"{joint}_sd"].to_numpy()) if f"{joint}_sd" in trial else 0.0
        ax.plot(t, value, lw=1, label="fit")
        ax.fill_between(t, value - 2 * sd, value + 2 * sd, alpha=0.3, lw=0)
        if truth is not None and joint in truth:
            true = truth.merge(
                trial[["subject", "session", "trial", "frame"]], on=["subject", "session", "trial", "frame"]
            )
            ax.plot(t[: len(true)], np.rad2deg(true[joint].to_numpy()), lw=1, ls="--", label="truth")
        ax.set_ylabel(f"{joint}\n(deg)", fontsize=7)
    np.atleast_1d(axes)[0].set_title(f"subject {first['subject']}, session {first['session']}, trial {first['trial']}")
    np.atleast_1d(axes)[-1].set_xlabel("time in trial (s)")
    fig.tight_layout()
    return fig


FIGURES = {
    "residual_per_marker": drawn_from("residuals")(residual_per_marker),
    "angle_traces": drawn_from("joint_angles")(lambda angles: angle_traces(angles, TRACE_JOINTS)),
}
