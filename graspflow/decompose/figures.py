"""Figures of the decompose stage (seed 001 Figs. 2-5, seed 002 Figs. 3 and 5, seed 003 Tables as bars)."""

from __future__ import annotations

import numpy as np

from graspflow.decompose.synergies import Synergies
from graspflow.hand.drawing import posture_strip
from graspflow.plotting import pyplot


def cumulative_variance(pca: Synergies):
    """Seed 001 Fig. 2: cumulative variance explained against the number of PCs."""
    plt = pyplot()
    cum = pca.extra["cumulative_variance_ratio"]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.bar(np.arange(1, len(cum) + 1), pca.extra["explained_variance_ratio"] * 100, color="#9fb7d9", label="per PC")
    ax.plot(np.arange(1, len(cum) + 1), cum * 100, "o-", color="#4c72b0", label="cumulative")
    ax.set_xlabel("principal component")
    ax.set_ylabel("variance explained (%)")
    ax.set_ylim(0, 102)
    ax.legend(loc="center right")
    fig.tight_layout()
    return fig


def posture_strips(syn: Synergies, joints, components: int = 2, steps: int = 5):
    """Seed 001 Figs. 3-5: mean + c * component for c across each component's coefficient range."""
    plt = pyplot()
    k = min(components, len(syn.components))
    fig = plt.figure(figsize=(2.0 * steps, 2.1 * k))
    for row in range(k):
        low, high = syn.coefficient_range[row]
        cs = np.linspace(low, high, steps)
        postures = syn.mean + cs[:, None] * syn.components[row]
        labels = [f"{syn.method} {row + 1}: c={c:+.2f}" for c in cs]
        posture_strip(fig, row, k, postures, labels, joint_names=joints)
    fig.tight_layout()
    return fig


def rmse_heatmap(rmse, joints):
    """Seed 002 Fig. 3a: RMSE (% of the largest joint value) per joint and number of primitives (max over trials)."""
    plt = pyplot()
    table = rmse.pivot_table(index="primitives", columns="joint", values="rmse_percent", aggfunc="max")[list(joints)]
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


def policy_splines(temporal: dict):
    """Seed 002 Fig. 5: modulation samples of every demonstration, K-Means milestones and the cubic splines."""
    plt = pyplot()
    policy, samples = temporal["policy"], temporal["samples"]
    k = policy.milestones_v.shape[1]
    t = np.linspace(0, 1, 200)
    curve = policy.modulation(t)
    fig, axes = plt.subplots(1, k, figsize=(3.6 * k, 3.0), squeeze=False)
    for i, ax in enumerate(axes[0]):
        ax.scatter(samples[:, 0], samples[:, 1 + i], s=4, c=temporal["owner"], cmap="tab10", alpha=0.6)
        ax.plot(policy.milestones_t[:, i], policy.milestones_v[:, i], "ks", ms=5)
        ax.plot(t, curve[:, i], "k-", lw=1.5)
        ax.set_title(f"v{i + 1}", fontsize=9)
        ax.set_xlabel("normalised time")
    fig.tight_layout()
    return fig


def multimodal_bars(table1):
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
