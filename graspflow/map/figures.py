"""Map figures, drawn from the stage's tables."""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.pipeline.contract import drawn_from
from graspflow.plotting import pyplot
from graspflow.robot.registry import DIGITS


def human_beside_robot(robot_postures: pd.DataFrame, n_grasps: int = 10):
    """Fingertips of the first grasps, human and each hand (position method, human palm frame, mm):
    side view (distal x against dorsal z) with the digits joined to the wrist."""
    plt = pyplot()
    frame = robot_postures[(robot_postures["method"] == "position") & (robot_postures["source"] == "joint_angles")]
    hands = list(dict.fromkeys(frame["hand"]))
    grasps = frame.drop_duplicates(["subject", "session", "trial"]).head(n_grasps)
    fig, axes = plt.subplots(len(hands), len(grasps), figsize=(1.6 * len(grasps), 1.9 * len(hands)), squeeze=False)
    for r, hand in enumerate(hands):
        rows = frame[frame["hand"] == hand].set_index(["subject", "session", "trial"])
        for c, (_, grasp) in enumerate(grasps.iterrows()):
            ax = axes[r, c]
            row = rows.loc[(grasp["subject"], grasp["session"], grasp["trial"])]
            for digit in DIGITS:
                hx, hz = row[f"human_{digit}_x"] * 1000, row[f"human_{digit}_z"] * 1000
                ax.plot([0, hx], [0, hz], color="0.6", lw=0.8)
                if f"robot_{digit}_x" in row and np.isfinite(row[f"robot_{digit}_x"]):
                    ax.plot(
                        [0, row[f"robot_{digit}_x"] * 1000], [0, row[f"robot_{digit}_z"] * 1000], color="C3", lw=0.8
                    )
                    ax.plot(row[f"robot_{digit}_x"] * 1000, row[f"robot_{digit}_z"] * 1000, "o", color="C3", ms=2)
                ax.plot(hx, hz, "o", color="0.3", ms=2)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_aspect("equal")
            if r == 0:
                ax.set_title(str(grasp["label"]).replace("_", " "), fontsize=6)
            if c == 0:
                ax.set_ylabel(hand, fontsize=8)
    fig.suptitle("fingertips, human (grey) and robot (red, in human units), side view", fontsize=9)
    fig.tight_layout()
    return fig


def tip_errors(retarget_errors: pd.DataFrame):
    """Median and 95th percentile tip error per hand and method (robot millimetres)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(max(6.0, 0.35 * len(retarget_errors)), 3))
    labels = [
        f"{h}\n{m}" + ("\nkeypoints" if s == "keypoints" else "")
        for s, h, m in zip(retarget_errors["source"], retarget_errors["hand"], retarget_errors["method"], strict=True)
    ]
    x = np.arange(len(labels))
    ax.bar(x - 0.2, retarget_errors["tip_error_median_m"] * 1000, 0.4, label="median")
    ax.bar(x + 0.2, retarget_errors["tip_error_p95_m"] * 1000, 0.4, label="95th percentile")
    ax.set_xticks(x, labels, fontsize=6)
    ax.set_ylabel("tip error (mm)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


FIGURES = {
    "human_beside_robot": drawn_from("robot_postures")(human_beside_robot),
    "tip_errors": drawn_from("retarget_errors")(tip_errors),
}
