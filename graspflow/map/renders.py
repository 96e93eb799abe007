"""The map stage's rendered figure: grasps of the human model beside each robot hand, drawn by MuJoCo.

Rendering needs a headless OpenGL (EGL or OSMesa); without one the stage says so and keeps its
matplotlib figures, which are drawn from its tables.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from graspflow.map.run import IDS, Retargeter
from graspflow.plotting import pyplot
from graspflow.robot.human import PALM_BODY, HumanHand
from graspflow.robot.render import Offscreen, palm_view

HUMAN_VIEW_DISTANCE_M = 0.33  # frames a human hand of about 19 cm; robots at their scale
CELL_PIXELS = 220


def _human_image(offscreen: Offscreen, human: HumanHand, angles: np.ndarray, joints: tuple[str, ...]) -> np.ndarray:
    model = human.model
    data = mujoco.MjData(model)
    for joint, value in zip(joints, angles, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = value
    for wrist in ("wrist_flex", "wrist_dev"):  # every hand is seen in its own palm frame
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, wrist) >= 0:
            data.qpos[model.joint(wrist).qposadr[0]] = 0.0
    mujoco.mj_kinematics(model, data)
    palm = model.body(PALM_BODY).id
    rotation = data.xmat[palm].reshape(3, 3)
    forward, up = palm_view(rotation)
    target = data.xpos[palm] + rotation @ np.array([0.09, 0.0, -0.02])
    return offscreen.render(model, data, target, forward, up, HUMAN_VIEW_DISTANCE_M)


def _robot_image(offscreen: Offscreen, retargeter: Retargeter, q: np.ndarray) -> np.ndarray:
    hand = retargeter.hand
    data = mujoco.MjData(hand.model)
    posture = q.copy()
    fixed = [hand.joints.index(j) for j in hand.spec.fixed_joints]
    posture[fixed] = hand.rest[fixed]  # the palm frame where the alignment was taken
    data.qpos[hand.qpos_index] = posture
    mujoco.mj_kinematics(hand.model, data)
    alignment = hand.alignment
    forward, up = palm_view(alignment.rotation)
    target = alignment.to_model(np.array([0.09, 0.0, -0.02]))
    return offscreen.render(hand.model, data, target, forward, up, HUMAN_VIEW_DISTANCE_M * alignment.scale)


def render_grasps(
    path: Path,
    postures: pd.DataFrame,
    joints: tuple[str, ...],
    robot_postures: pd.DataFrame,
    humans: Mapping[str, HumanHand],
    retargeters: Mapping[str, Retargeter],
    n_grasps: int,
    method: str = "position",
) -> str:
    """Write the grid (rows: the human, then each hand by ``method``; columns: the first grasps of
    different types) to ``path``; returns a line for the summary."""
    try:
        offscreen = Offscreen(CELL_PIXELS, CELL_PIXELS)
    except RuntimeError as exc:
        return f"rendered figure skipped: {exc}"
    try:
        grasps = postures.drop_duplicates("label").head(n_grasps)
        chosen = robot_postures[robot_postures["method"] == method].set_index(["hand", *IDS])
        rows = {
            "human": [
                _human_image(offscreen, humans[g["subject"]], g[list(joints)].to_numpy(float), joints)
                for _, g in grasps.iterrows()
            ]
        }
        for name, retargeter in retargeters.items():
            columns = [f"q_{j}" for j in retargeter.hand.joints]
            rows[name] = [
                _robot_image(offscreen, retargeter, chosen.loc[(name, *(g[c] for c in IDS)), columns].to_numpy(float))
                for _, g in grasps.iterrows()
            ]
    finally:
        offscreen.close()
    plt = pyplot()
    fig, axes = plt.subplots(len(rows), len(grasps), figsize=(1.5 * len(grasps), 1.55 * len(rows)), squeeze=False)
    for r, (name, images) in enumerate(rows.items()):
        for c, image in enumerate(images):
            ax = axes[r, c]
            ax.imshow(image)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(str(grasps.iloc[c]["label"]).replace("_", " "), fontsize=6)
            if c == 0:
                ax.set_ylabel(name, fontsize=8)
    fig.suptitle(f"final postures: the fitted human hand and each robot hand ({method} retargeting)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return f"rendered {len(grasps)} grasps on {len(retargeters)} hands (MuJoCo, headless OpenGL) to {path.name}"
