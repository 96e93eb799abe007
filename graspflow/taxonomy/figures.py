"""Figures of the taxonomy stage (the eigenspaces paper's Figs. 1, 3, 4 and 5), drawn from its tables alone."""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.hand.drawing import draw_hand, hand_keypoints
from graspflow.hand.joints import all_known_joints
from graspflow.pipeline.contract import drawn_from
from graspflow.plotting import pyplot


def _subjects(frame: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(frame["subject"].astype(str)))


def delta_histograms(assignments: pd.DataFrame, eigenspaces: pd.DataFrame):
    """Histograms of delta with Multiple Eigenspaces and with PCA, side by side per subject (Fig. 5)."""
    plt = pyplot()
    subjects = _subjects(assignments)
    fig, axes = plt.subplots(len(subjects), 2, figsize=(8, 2.6 * len(subjects)), squeeze=False, sharex=True)
    deltas = assignments[["nearest_delta", "pca_delta"]].to_numpy(float)
    bins = np.linspace(0.0, float(np.nanmax(deltas)), 30)
    counts = eigenspaces.groupby(eigenspaces["subject"].astype(str)).size()
    for row, subject in zip(axes, subjects, strict=True):
        mine = assignments[assignments["subject"].astype(str) == subject]
        for ax, column, title in (
            (row[0], "nearest_delta", f"{subject}: Multiple Eigenspaces ({counts.get(subject, 0)})"),
            (row[1], "pca_delta", f"{subject}: PCA baseline"),
        ):
            values = mine[column].to_numpy(float)
            ax.hist(values[np.isfinite(values)], bins=bins, color="#4c72b0")
            ax.axvline(0.5, color="0.4", ls=":", lw=1)
            ax.set_title(f"{title}: {np.mean(values <= 0.5):.0%} <= 0.5 rad", fontsize=9)
            ax.set_ylabel("postures")
    for ax in axes[-1]:
        ax.set_xlabel("delta (rad)")
    fig.tight_layout()
    return fig


def eigenspace_extremes(eigenspaces: pd.DataFrame, basis: pd.DataFrame, per_subject: int = 6):
    """For each 1-D eigenspace, the hand at both extremes of its postures' range (Figs. 1, 3, 4)."""
    plt = pyplot()
    lines = eigenspaces[eigenspaces["dimension"] == 1].sort_values(["subject", "size"], ascending=[True, False])
    picks = lines.groupby("subject", sort=False).head(per_subject)
    if picks.empty:
        fig, ax = plt.subplots(figsize=(4, 1.5))
        ax.text(0.5, 0.5, "no 1-D eigenspace", ha="center", va="center")
        ax.set_axis_off()
        return fig
    known = set(all_known_joints())
    joints = [c for c in basis.columns if c in known]
    pairs_per_row = 3
    rows = -(-len(picks) // pairs_per_row)
    fig = plt.figure(figsize=(4.0 * pairs_per_row, 2.1 * rows))
    for index, (_, space) in enumerate(picks.iterrows()):
        vectors = basis[(basis["subject"] == space["subject"]) & (basis["eigenspace"] == space["eigenspace"])]
        mean = vectors.loc[vectors["vector"] == "mean", joints].to_numpy(float)[0]
        direction = vectors[vectors["vector"] == "direction_1"].iloc[0]
        ends = mean + np.array([[direction["coordinate_min"]], [direction["coordinate_max"]]]) * direction[
            joints
        ].to_numpy(float)
        points = hand_keypoints(ends, joints)
        for col in range(2):
            ax = fig.add_subplot(rows, 2 * pairs_per_row, 2 * index + col + 1, projection="3d")
            title = (
                f"{space['subject']} E{space['eigenspace']} {space['taxonomy_label']} (n={space['size']})"
                if col == 0
                else "other end"
            )
            draw_hand(ax, points[col], title=title)
    fig.tight_layout()
    return fig


def eigenspace_sizes(eigenspaces: pd.DataFrame):
    """Size and dimension of every eigenspace, per subject."""
    plt = pyplot()
    subjects = _subjects(eigenspaces)
    fig, axes = plt.subplots(1, len(subjects), figsize=(4.2 * len(subjects), 3.2), squeeze=False)
    colours = {1: "#4c72b0", 2: "#dd8452", 3: "#55a868"}
    for ax, subject in zip(axes[0], subjects, strict=True):
        mine = eigenspaces[eigenspaces["subject"].astype(str) == subject].sort_values("size", ascending=False)
        ax.bar(
            range(len(mine)),
            mine["size"],
            color=[colours.get(int(d), "0.5") for d in mine["dimension"]],
        )
        ax.set_xticks(range(len(mine)), mine["taxonomy_label"], rotation=75, fontsize=7)
        ax.set_ylabel("postures")
        ax.set_title(f"{subject}: eigenspaces (colour = dimension 1/2/3)", fontsize=9)
    fig.tight_layout()
    return fig


FIGURES = {
    "delta_histograms": drawn_from("assignments", "eigenspaces")(delta_histograms),
    "eigenspace_extremes": drawn_from("eigenspaces", "eigenspace_basis")(eigenspace_extremes),
    "eigenspace_sizes": drawn_from("eigenspaces")(eigenspace_sizes),
}
