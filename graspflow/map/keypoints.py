"""ContactPose hand keypoints as a map source: the fingertips straight from the 21 OpenPose keypoints.

The palm frame of a keypoint hand follows docs/hand_conventions.md: origin at the wrist keypoint, x
towards the middle finger's MCP (keypoint 9), y the part of the index MCP's offset (keypoint 5) across
that line (radial), z dorsal. A left hand's frame is the mirror image (z = y x x instead of x x y). Its
tips go onto the hand's left model where the registry has one (``<hand>_left``, whose palm frame is
mirrored the same way), else onto the right model: a mirrored left model's joint values. The tips are
OpenPose keypoints 4, 8, 12, 16 and 20.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.map.run import Retargeter, posture_columns
from graspflow.robot.registry import DIGITS

KEYPOINT_IDS = ["subject", "session", "trial", "frame", "side"]


def _points(frame: pd.DataFrame, name: str) -> np.ndarray:
    columns = [f"{name}_{axis}" for axis in "xyz"]
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InputError(f"map: keypoints: no column {missing[0]}")
    return frame[columns].to_numpy(dtype=float)


def keypoint_palm_tips(frame: pd.DataFrame) -> np.ndarray:
    """Fingertips (N, 5, 3) in each hand's palm frame, left hands mirrored; ``frame`` has the ingest
    ``keypoints`` columns and ``side`` (left or right)."""
    wrist, index, middle = (_points(frame, k) for k in ("wrist", "index_1", "middle_1"))
    x = middle - wrist
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    radial = index - wrist
    y = radial - np.sum(radial * x, axis=1, keepdims=True) * x
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    z = np.cross(x, y)
    left = frame["side"].astype(str).str.lower().eq("left").to_numpy()
    z[left] = -z[left]
    rotation = np.stack([x, y, z], axis=2)  # columns: the palm axes in the recording's frame
    tips = np.stack([_points(frame, f"{digit}_4") for digit in DIGITS], axis=1) - wrist[:, None]
    return np.einsum("nki,nij->nkj", tips, rotation)


def keypoint_grasps(keypoints: pd.DataFrame, trials: pd.DataFrame, max_grasps: int | None) -> pd.DataFrame:
    """One row per recorded hand of each grasp (its first valid frame), labelled ``object_intent``,
    thinned evenly to ``max_grasps``."""
    frame = keypoints.rename(columns={"hand": "side"})
    points = [c for c in frame.columns if c.endswith(("_x", "_y", "_z"))]
    frame = frame[np.all(np.isfinite(frame[points].to_numpy(dtype=float)), axis=1)]
    frame = frame.sort_values(KEYPOINT_IDS).drop_duplicates(["subject", "session", "trial", "side"])
    info = trials[["subject", "session", "trial", "object", "intent"]].drop_duplicates(["subject", "session", "trial"])
    frame = frame.merge(info, on=["subject", "session", "trial"], how="left")
    frame["label"] = frame["object"].astype(str) + "_" + frame["intent"].astype(str)
    if max_grasps is not None and len(frame) > max_grasps:
        frame = frame.iloc[np.linspace(0, len(frame) - 1, max_grasps).round().astype(int)]
    if not len(frame):
        raise InputError("map: keypoints: no hand with all 21 keypoints")
    return frame.reset_index(drop=True)


def map_keypoint_postures(
    grasps: pd.DataFrame,
    angles: pd.DataFrame | None,
    retargeters: Mapping[str, Retargeter],
    methods: list[str],
    left_models: Mapping[str, Retargeter] | None = None,
) -> tuple[pd.DataFrame, list[str]]:
    """The keypoint grasps onto every hand: ``position`` and ``vector`` from the keypoint tips, ``joint``
    from the fit's ``keypoint_angles`` of the same hands (when the fit wrote them). ``left_models`` maps
    a hand to its left model's retargeter: that hand's left grasps go there (rows of ``<hand>_left``)."""
    left_models = left_models or {}
    all_tips = keypoint_palm_tips(grasps)
    is_left = grasps["side"].astype(str).str.lower().eq("left").to_numpy()
    mirrored = [name for name in retargeters if name not in left_models]
    notes = [
        f"keypoints: {len(grasps)} ContactPose hands ({int(is_left.sum())} left: onto "
        f"{', '.join(r.hand.name for r in left_models.values()) or 'no left model'}"
        + (f"; mirrored onto {', '.join(mirrored)}" if mirrored else "")
        + ")"
    ]
    pieces = []
    joints: tuple[str, ...] = ()
    values = np.zeros((len(grasps), 0))
    if angles is not None:
        angles = angles.rename(columns={"hand": "side"})
        joints = tuple(c for c in angles.columns if c not in (*KEYPOINT_IDS, "label"))
        matched = grasps[KEYPOINT_IDS].merge(angles, on=KEYPOINT_IDS, how="left")
        values = matched[list(joints)].to_numpy(dtype=float)
    jobs = []
    for name, retargeter in retargeters.items():
        if name in left_models:
            jobs += [(retargeter, ~is_left), (left_models[name], is_left)]
        else:
            jobs.append((retargeter, np.ones(len(grasps), dtype=bool)))
    for retargeter, rows in jobs:
        if not rows.any():
            continue
        name, tips = retargeter.hand.name, all_tips[rows]
        for method in methods:
            if method == "joint" and (angles is None or not np.all(np.isfinite(values[rows]))):
                notes.append(f"{name}/joint on keypoints: skipped (no fit keypoint_angles for every grasp)")
                continue
            mapped, _ = retargeter.map(method, values[rows], joints, tips)
            columns = posture_columns(retargeter, mapped, retargeter.targets(tips), tips)
            piece = grasps.loc[rows, [*KEYPOINT_IDS, "label"]].copy()
            piece.insert(0, "method", method)
            piece.insert(0, "hand", name)
            piece.insert(0, "source", "keypoints")
            pieces.append(pd.concat([piece, pd.DataFrame(columns, index=piece.index)], axis=1))
    return (pd.concat(pieces, ignore_index=True) if pieces else pd.DataFrame()), notes
