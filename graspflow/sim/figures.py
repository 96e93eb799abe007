"""Simulate figures, drawn from the stage's ``grasps`` table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.pipeline.contract import drawn_from
from graspflow.plotting import pyplot


def table_i(grasps: pd.DataFrame):
    """Seed 002 Table I's analog: each hand's grade (0-4) per object and preshape mode."""
    plt = pyplot()
    hands = list(dict.fromkeys(grasps["hand"]))
    objects = list(dict.fromkeys(grasps["object"]))
    rows = list(dict.fromkeys(zip(grasps["mode"], grasps["k"], strict=True)))
    labels = [f"k = {k}" if mode == "policy" else "envelope only" for mode, k in rows]
    fig, axes = plt.subplots(1, len(hands), figsize=(2.2 + 0.45 * len(objects) * len(hands), 2.6), squeeze=False)
    for ax, hand in zip(axes[0], hands, strict=True):
        mine = grasps[grasps["hand"] == hand].set_index(["mode", "k", "object"])["grade"]
        grid = np.full((len(rows), len(objects)), np.nan)
        for r, (mode, k) in enumerate(rows):
            for c, obj in enumerate(objects):
                if (mode, k, obj) in mine.index:
                    grid[r, c] = mine.loc[(mode, k, obj)]
        ax.imshow(grid, cmap="viridis", vmin=0, vmax=4, aspect="auto")
        for r in range(len(rows)):
            for c in range(len(objects)):
                if np.isfinite(grid[r, c]):
                    ax.text(c, r, f"{int(grid[r, c])}", ha="center", va="center", color="w", fontsize=7)
        ax.set_xticks(range(len(objects)), [o.replace("_", " ") for o in objects], rotation=60, ha="right", fontsize=6)
        ax.set_yticks(range(len(rows)), labels if ax is axes[0][0] else [""] * len(rows), fontsize=7)
        ax.set_title(hand, fontsize=8)
    fig.suptitle("grade of stability (seed 002 Table II scale: 0 not lifted ... 4)", fontsize=9)
    fig.tight_layout()
    return fig


def slip_forces(grasps: pd.DataFrame):
    """The weakest direction's slip force of every lifted grasp, per hand."""
    plt = pyplot()
    lifted = grasps[grasps["lifted"]]
    hands = list(dict.fromkeys(grasps["hand"]))
    fig, ax = plt.subplots(figsize=(5, 3))
    for k, hand in enumerate(hands):
        values = lifted.loc[lifted["hand"] == hand, "weakest_slip_n"].to_numpy(dtype=float)
        ax.scatter(np.full(len(values), k) + np.linspace(-0.2, 0.2, max(1, len(values)))[: len(values)], values, s=10)
    for band in (8.8, 28.6, 69.0):
        ax.axhline(band, color="0.7", lw=0.6, ls="--")
    ax.set_xticks(range(len(hands)), hands, fontsize=7)
    ax.set_ylabel("weakest slip force (N)")
    fig.tight_layout()
    return fig


FIGURES = {
    "table_i": drawn_from("grasps")(table_i),
    "slip_forces": drawn_from("grasps")(slip_forces),
}
