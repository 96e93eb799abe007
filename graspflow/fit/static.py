"""Static fits of hand keypoints (ContactPose, OpenPose 21) to the ``contactpose23`` model (the contactpose paper).

The contactpose paper turns each grasp's 21 keypoints into 23 angles; the thumb base and the finger bases are
"calculated as mean over all the hand shapes of all participants". Here the digit bases (MCP and CMC
positions, the thumb base orientation) and bone lengths are calibrated per participant over all of
their grasps, the thumb CMC rotation (not one of the 23) is held at its mean over all hands (found in
a first pass where it is free), and the wrist does not exist (the palm is the root). A left hand is
mirrored (y -> -y) and fitted as a right hand, so both hands share the angle conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.config.executors import DaskExecutor, JoblibExecutor, map_jobs
from graspflow.fit.calibration import calibrate
from graspflow.fit.config import CalibrationSettings
from graspflow.fit.ik import initial_posture
from graspflow.hand.joints import CONTACTPOSE23, OPENPOSE21
from graspflow.hand.keypoints import keypoint_layout
from graspflow.hand.model import CONTACTPOSE23_LOCKED, HandGeometry, HandModel
from graspflow.io.artifacts import Column, Table

KEYPOINT_TABLES = ("keypoint_angles", "keypoint_residuals")


@dataclass
class StaticFit:
    tables: dict[str, Table]
    summary: list[str]


def _hand_points(keypoints: pd.DataFrame) -> np.ndarray:
    columns = [f"{k}_{a}" for k in OPENPOSE21 for a in "xyz"]
    points = keypoints[columns].to_numpy(np.float64, copy=True).reshape(len(keypoints), len(OPENPOSE21), 3)
    left = (keypoints["hand"] == "left").to_numpy()
    points[left, :, 1] *= -1.0  # mirror a left hand into a right one
    return points


# ContactPose hands have no forearm: the wrist is locked; contactpose23 also holds the thumb CMC rotation.
_NO_WRIST = ("wrist_flex", "wrist_dev")


def _rotation_index(model: HandModel) -> int:
    return int(model.tree.index(["thumb_cmc_rot"])[0])


def _calibrate_participant(points: np.ndarray, frames: int, max_nfev: int) -> tuple[HandModel, np.ndarray]:
    """Bones of one participant from their hands, and a first posture per hand (thumb rotation free)."""
    geometry = HandGeometry.nominal()
    start = HandModel.create(keypoint_layout(geometry), geometry)
    free, rest = start.tree.free_except(_NO_WRIST), np.zeros(len(start.tree))
    chosen = np.arange(len(points))[:: max(1, len(points) // frames)][:frames]
    calibration = calibrate(
        start,
        points,
        chosen,
        free,
        rest,
        settings=CalibrationSettings(
            frames=frames,
            soft_tissue=False,
            max_nfev=max_nfev,
            tolerance=1e-6,  # the bones of a participant's few hands: converged further, the fit takes twice as long
            marker_sd_mm=3.0,
            offset_prior_mm=(5.0, 0.2, 0.2),
        ),
    )
    model = calibration.apply(start)
    return model, np.array([initial_posture(model, p, free, rest)[0] for p in points])


def _final_postures(model: HandModel, points: np.ndarray, first: np.ndarray, rotation: float):
    """Postures with the thumb rotation held at ``rotation``, and each keypoint's residual."""
    postures, errors = [], []
    free = model.tree.free_except(CONTACTPOSE23_LOCKED)
    for p, start in zip(points, first, strict=True):
        q0 = start.copy()
        q0[_rotation_index(model)] = rotation
        q, _ = initial_posture(model, p, free, q0)
        postures.append(q)
        errors.append(np.linalg.norm(model.points(q)[0] - p, axis=1))
    return np.array(postures), np.array(errors)


def fit_keypoints(
    keypoints: pd.DataFrame,
    *,
    frames_per_participant: int = 30,
    max_nfev: int = 40,
    executor: JoblibExecutor | DaskExecutor | None = None,
) -> StaticFit:
    """Angles of every valid hand in ``keypoints`` (the ingest table); participants in parallel on the executor
    (None: one after the other in this process)."""
    executor = executor or JoblibExecutor(workers=1)
    points = _hand_points(keypoints)
    groups = [np.flatnonzero(keypoints.index.isin(rows.index)) for _, rows in keypoints.groupby("subject", sort=False)]
    first = map_jobs(executor, _calibrate_participant, [(points[g], frames_per_participant, max_nfev) for g in groups])
    mean_rotation = float(np.mean(np.concatenate([q[:, _rotation_index(m)] for m, q in first])))
    final = map_jobs(
        executor,
        _final_postures,
        [(model, points[g], q, mean_rotation) for (model, q), g in zip(first, groups, strict=True)],
    )
    angle_rows, residual_rows = [], []
    joints = first[0][0].tree.index(CONTACTPOSE23)
    for g, (postures, errors) in zip(groups, final, strict=True):
        for i, q, e in zip(g, postures, errors, strict=True):
            ids = keypoints.iloc[i][["subject", "session", "trial", "frame", "hand"]].to_dict()
            angle_rows.append(
                {
                    **ids,
                    **{j: q[k] for j, k in zip(CONTACTPOSE23, joints, strict=True)},
                    "thumb_cmc_rot": mean_rotation,
                    "residual_rms_m": float(np.sqrt(np.mean(e**2))),
                }
            )
            residual_rows.append({**ids, **dict(zip(OPENPOSE21, e, strict=True))})
    angles = pd.DataFrame(angle_rows)
    residuals = pd.DataFrame(residual_rows)
    columns = {j: Column("rad", "fitted joint angle (contactpose23)") for j in CONTACTPOSE23}
    columns["thumb_cmc_rot"] = Column(
        "rad", "thumb CMC rotation held at its mean over all hands (the contactpose paper)"
    )
    columns["residual_rms_m"] = Column("m", "RMS keypoint residual of this hand")
    summary = [
        f"{len(angles)} hands of {keypoints['subject'].nunique()} participants fitted to contactpose23: "
        f"keypoint residual {np.sqrt(np.mean(angles['residual_rms_m'] ** 2)) * 1000:.2f} mm RMS, "
        f"thumb CMC rotation held at {np.rad2deg(mean_rotation):.1f} deg"
    ]
    return StaticFit(
        {
            "keypoint_angles": Table(angles, columns),
            "keypoint_residuals": Table(residuals, {k: Column("m", "keypoint residual") for k in OPENPOSE21}),
        },
        summary,
    )
