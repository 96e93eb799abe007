"""Hand pictures: a posture drawn as the bones of the kinematic model in 3-D (matplotlib lines)."""

from __future__ import annotations

import numpy as np

from graspflow.hand.joints import GABICCINI26, OPENPOSE21
from graspflow.hand.keypoints import keypoint_layout
from graspflow.hand.model import HandGeometry, HandModel

# Bones between OpenPose-21 keypoints: wrist to each digit's base, then along each digit.
_BONES = [(0, base) for base in (1, 5, 9, 13, 17)] + [
    (start + k, start + k + 1) for start in (1, 5, 9, 13, 17) for k in range(3)
]
_PALM = [(5, 9), (9, 13), (13, 17)]
_DIGIT_COLOURS = {"thumb": "#c0392b", "index": "#d68910", "middle": "#229954", "ring": "#2471a3", "little": "#7d3c98"}


def hand_keypoints(postures: np.ndarray, joint_names=GABICCINI26, geometry: HandGeometry | None = None) -> np.ndarray:
    """OpenPose-21 points (n, 21, 3) of postures given in ``joint_names`` (other joints at zero)."""
    postures = np.atleast_2d(np.asarray(postures, dtype=float))
    geometry = geometry or HandGeometry.nominal()
    model = HandModel.create(keypoint_layout(geometry), geometry)
    q = np.zeros((len(postures), len(model.tree)))
    q[:, model.tree.index(list(joint_names))] = postures
    return model.points(q)


def draw_hand(
    ax, keypoints: np.ndarray, *, alpha: float = 1.0, title: str | None = None, elev: float = 35.0, azim: float = -125.0
) -> None:
    """Draw one hand (21, 3) on a 3-D axis, seen obliquely from the thumb side so that flexion shows."""
    k = keypoints * 1000.0  # mm
    for a, b in _PALM:
        ax.plot(*k[[a, b]].T, color="0.55", lw=1.2, alpha=alpha)
    for a, b in _BONES:
        digit = OPENPOSE21[b].split("_")[0]
        ax.plot(*k[[a, b]].T, color=_DIGIT_COLOURS.get(digit, "0.3"), lw=2.0, alpha=alpha, solid_capstyle="round")
    ax.scatter(*k.T, s=6, color="0.2", alpha=alpha)
    centre = k.mean(axis=0)
    half = 75.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.view_init(elev=elev, azim=azim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=8)


def posture_strip(fig, row: int, n_rows: int, postures: np.ndarray, labels: list[str], joint_names=GABICCINI26):
    """One row of hand pictures, e.g. mean - c*PC ... mean + c*PC (the contactpose paper's Figs. 3 and 4)."""
    points = hand_keypoints(postures, joint_names)
    for col, (p, label) in enumerate(zip(points, labels, strict=True)):
        ax = fig.add_subplot(n_rows, len(points), row * len(points) + col + 1, projection="3d")
        draw_hand(ax, p, title=label)
