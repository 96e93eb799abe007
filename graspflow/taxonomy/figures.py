"""Figures of the taxonomy stage (seed 000 Figs. 1, 3, 4 and 5)."""

from __future__ import annotations

import numpy as np

from graspflow.hand.drawing import draw_hand, hand_keypoints
from graspflow.hand.joints import INNER_HAND_JOINTS
from graspflow.plotting import pyplot
from graspflow.taxonomy.run import SubjectTaxonomy


def delta_histograms(subjects: list[SubjectTaxonomy], pca_components: int):
    """Histograms of delta with Multiple Eigenspaces and with PCA, side by side per subject (Fig. 5)."""
    plt = pyplot()
    fig, axes = plt.subplots(len(subjects), 2, figsize=(8, 2.6 * len(subjects)), squeeze=False, sharex=True)
    top = max(float(np.nanmax(np.r_[s.me_delta, s.pca_delta])) for s in subjects)
    bins = np.linspace(0.0, top, 30)
    for row, s in zip(axes, subjects, strict=True):
        for ax, values, title in (
            (row[0], s.me_delta, f"{s.subject}: Multiple Eigenspaces ({s.model.n_eigenspaces_})"),
            (row[1], s.pca_delta, f"{s.subject}: PCA, {pca_components} PCs"),
        ):
            ax.hist(values[np.isfinite(values)], bins=bins, color="#4c72b0")
            ax.axvline(0.5, color="0.4", ls=":", lw=1)
            share = np.mean(values <= 0.5)
            ax.set_title(f"{title}: {share:.0%} <= 0.5 rad", fontsize=9)
            ax.set_ylabel("postures")
    for ax in axes[-1]:
        ax.set_xlabel("delta (rad, 24 joints)")
    fig.tight_layout()
    return fig


def eigenspace_extremes(subjects: list[SubjectTaxonomy], per_subject: int = 6):
    """For each 1-D eigenspace, the hand at both extremes of its postures' range (Figs. 1, 3, 4)."""
    plt = pyplot()
    picks = []
    for s in subjects:
        lines = [j for j in range(s.model.n_eigenspaces_) if s.model.dimensions_[j] == 1]
        lines = sorted(lines, key=lambda j: -len(s.model.members_[j]))[:per_subject]
        picks += [(s, j) for j in lines]
    if not picks:
        fig, ax = plt.subplots(figsize=(4, 1.5))
        ax.text(0.5, 0.5, "no 1-D eigenspace", ha="center", va="center")
        ax.set_axis_off()
        return fig
    pairs_per_row = 3
    rows = -(-len(picks) // pairs_per_row)
    fig = plt.figure(figsize=(4.0 * pairs_per_row, 2.1 * rows))
    for index, (s, j) in enumerate(picks):
        low, high = s.coordinate_ranges[j]
        ends = s.model.means_[j] + np.array([[low[0]], [high[0]]]) @ s.model.bases_[j]
        points = hand_keypoints(ends, INNER_HAND_JOINTS)
        for col in range(2):
            ax = fig.add_subplot(rows, 2 * pairs_per_row, 2 * index + col + 1, projection="3d")
            title = f"{s.subject} E{j} {s.names[j]} (n={len(s.model.members_[j])})" if col == 0 else "other end"
            draw_hand(ax, points[col], title=title)
    fig.tight_layout()
    return fig


def eigenspace_sizes(subjects: list[SubjectTaxonomy]):
    """Size and dimension of every eigenspace, per subject."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(subjects), figsize=(4.2 * len(subjects), 3.2), squeeze=False)
    colours = {1: "#4c72b0", 2: "#dd8452", 3: "#55a868"}
    for ax, s in zip(axes[0], subjects, strict=True):
        sizes = [len(m) for m in s.model.members_]
        dims = s.model.dimensions_
        order = np.argsort(sizes)[::-1]
        ax.bar(
            range(len(order)),
            [sizes[j] for j in order],
            color=[colours.get(int(dims[j]), "0.5") for j in order],
        )
        ax.set_xticks(range(len(order)), [s.names[j] for j in order], rotation=75, fontsize=7)
        ax.set_ylabel("postures")
        ax.set_title(f"{s.subject}: eigenspaces (colour = dimension 1/2/3)", fontsize=9)
    fig.tight_layout()
    return fig
