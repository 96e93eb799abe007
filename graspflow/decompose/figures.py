"""Figures of the decompose stage (the contactpose paper's Figs. 2-5, the kinaesthetic paper's Figs. 3 and 5, the
multimodal paper's Table 1 as bars).

Every figure is drawn from the stage's tables alone (``synergies``, ``pca_variance``, ``temporal_*``,
``multimodal_table1``), so it can be redrawn from the artifacts. Per-subject tables show their first subject.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.decompose.temporal import milestone_splines
from graspflow.hand.drawing import posture_strip
from graspflow.hand.joints import all_known_joints
from graspflow.pipeline.contract import drawn_from
from graspflow.plotting import pyplot


def _first_subject(frame: pd.DataFrame) -> pd.DataFrame:
    if "subject" not in frame.columns or frame.empty:
        return frame
    return frame[frame["subject"] == frame["subject"].iloc[0]]


def cumulative_variance(pca_variance: pd.DataFrame):
    """The contactpose paper's Fig. 2: cumulative variance explained against the number of PCs."""
    plt = pyplot()
    table = _first_subject(pca_variance)
    pcs = table["component"].to_numpy()
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.bar(pcs, table["explained_variance_ratio"] * 100, color="#9fb7d9", label="per PC")
    ax.plot(pcs, table["cumulative_variance_ratio"] * 100, "o-", color="#4c72b0", label="cumulative")
    ax.set_xlabel("principal component")
    ax.set_ylabel("variance explained (%)")
    ax.set_ylim(0, 102)
    ax.legend(loc="center right")
    fig.tight_layout()
    return fig


def posture_strips(synergies: pd.DataFrame, method: str, components: int = 2, steps: int = 5):
    """The contactpose paper's Figs. 3-5: mean + c * component for c across each component's coefficient range."""
    rows = _first_subject(synergies[synergies["method"] == method])
    if rows.empty:
        return None
    plt = pyplot()
    known = set(all_known_joints())
    joints = [c for c in rows.columns if c in known and rows[c].notna().all()]
    mean = rows.loc[rows["component"] == 0, joints].to_numpy(float)[0]
    vectors = rows[rows["component"] > 0].sort_values("component")
    k = min(components, len(vectors))
    fig = plt.figure(figsize=(2.0 * steps, 2.1 * k))
    for row, (_, component) in enumerate(vectors.head(k).iterrows()):
        cs = np.linspace(component["coefficient_min"], component["coefficient_max"], steps)
        postures = mean + cs[:, None] * component[joints].to_numpy(float)
        labels = [f"{method} {row + 1}: c={c:+.2f}" for c in cs]
        posture_strip(fig, row, k, postures, labels, joint_names=joints)
    fig.tight_layout()
    return fig


def rmse_heatmap(rmse: pd.DataFrame):
    """The kinaesthetic paper's Fig. 3a: RMSE (% of the largest joint value) per joint and number of
    primitives (max over trials)."""
    plt = pyplot()
    joints = list(dict.fromkeys(rmse["joint"]))
    table = rmse.pivot_table(index="primitives", columns="joint", values="rmse_percent", aggfunc="max")[joints]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [3, 2]})
    image = ax.imshow(table.to_numpy(), cmap="viridis", aspect="auto", vmin=0, vmax=max(35.0, float(table.max().max())))
    ax.set_xticks(range(len(joints)), joints, rotation=60, fontsize=7)
    ax.set_yticks(range(len(table)), table.index)
    ax.set_ylabel("primitives k")
    ax.set_title("max RMSE over demonstrations (%)", fontsize=9)
    fig.colorbar(image, ax=ax)
    per_trial = rmse.groupby(["session", "trial", "primitives"])["rmse_percent"].mean().unstack()
    bx.boxplot([per_trial[k].dropna() for k in per_trial.columns], positions=list(per_trial.columns))
    bx.set_xlabel("primitives k")
    bx.set_ylabel("mean RMSE per demonstration (%)")
    fig.tight_layout()
    return fig


def policy_splines(modulation: pd.DataFrame, milestones: pd.DataFrame):
    """The kinaesthetic paper's Fig. 5: modulation samples of every demonstration, K-Means milestones and the
    cubic splines,
    for the object with the most demonstrations."""
    plt = pyplot()
    counts = modulation.groupby("object")["demonstration"].nunique()
    name = counts.index[int(np.argmax(counts.to_numpy()))]
    samples = modulation[modulation["object"] == name]
    mine = milestones[milestones["object"] == name]
    k = int(mine["primitive"].max())
    knots_t = np.column_stack([mine.loc[mine["primitive"] == i, "t"].to_numpy() for i in range(1, k + 1)])
    knots_v = np.column_stack([mine.loc[mine["primitive"] == i, "v"].to_numpy() for i in range(1, k + 1)])
    t = np.linspace(0, 1, 200)
    curve = milestone_splines(knots_t, knots_v, t)
    fig, axes = plt.subplots(1, k, figsize=(3.6 * k, 3.0), squeeze=False)
    for i, ax in enumerate(axes[0]):
        ax.scatter(samples["t"], samples[f"v{i + 1}"], s=4, c=samples["demonstration"], cmap="tab10", alpha=0.6)
        ax.plot(knots_t[:, i], knots_v[:, i], "ks", ms=5)
        ax.plot(t, curve[:, i], "k-", lw=1.5)
        ax.set_title(f"{name}: v{i + 1}", fontsize=9)
        ax.set_xlabel("normalised time")
    fig.tight_layout()
    return fig


def multimodal_bars(table1: pd.DataFrame):
    """Table 1 as bars: NMSE (x 1e3) on training and test objects by method and number of components."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharey=False)
    methods = list(dict.fromkeys(table1["method"]))
    comps = list(dict.fromkeys(table1["components"]))
    width = 0.8 / len(methods)
    for ax, split in zip(axes, ("train", "test"), strict=True):
        for i, method in enumerate(methods):
            rows = table1[table1["method"] == method].set_index("components").reindex(comps)
            ax.bar(np.arange(len(comps)) + i * width, rows[f"nmse_{split}"] * 1000, width, label=method)
        ax.set_xticks(np.arange(len(comps)) + 0.4 - width / 2, comps)
        ax.set_xlabel("components")
        ax.set_ylabel("NMSE x 1e3")
        ax.set_title(f"{split} objects", fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


FIGURES = {
    "pca_cumulative_variance": drawn_from("pca_variance")(cumulative_variance),
    "pca_posture_strips": drawn_from("synergies")(lambda s: posture_strips(s, "pca")),
    "ica_posture_strips": drawn_from("synergies")(lambda s: posture_strips(s, "ica", components=3)),
    "keypoint_pca_cumulative_variance": drawn_from("keypoint_pca_variance")(cumulative_variance),
    "keypoint_pca_posture_strips": drawn_from("keypoint_synergies")(lambda s: posture_strips(s, "pca")),
    "keypoint_ica_posture_strips": drawn_from("keypoint_synergies")(lambda s: posture_strips(s, "ica", components=3)),
    "temporal_rmse": drawn_from("temporal_rmse")(rmse_heatmap),
    "temporal_policy_splines": drawn_from("temporal_modulation", "temporal_milestones")(policy_splines),
    "multimodal_table1": drawn_from("multimodal_table1")(multimodal_bars),
}
