"""Postures of grasp movements: N frames spanning each grasp movement (the eigenspaces paper, section 2).

The eigenspaces paper keeps "only 20 frames of each interval, which contain in full the grasping movement". A
movement here runs from its onset (the hand leaves its starting posture) to the start of the hold
(the first still stretch after the hand has moved most of its way); the N frames are spread evenly
over it, so they follow the hand from rest through the preshape to the grasp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import savgol_filter

from graspflow.errors import InputError

# A trial whose postures stay this close to its first ones holds one posture: its speeds are rounding only.
_NO_MOVEMENT_RAD = 1e-9


@dataclass(frozen=True)
class MovementWindow:
    onset: int
    end: int  # inclusive


def movement_window(
    angles: np.ndarray,
    rate_hz: float,
    *,
    closing_only: bool = False,
    onset_fraction: float = 0.1,
    still_fraction: float = 0.15,
    smoothing_s: float = 0.3,
) -> MovementWindow:
    """Onset and hold start of the one grasp movement in a trial's joint angles (n_frames, n_joints).

    Speed comes from a Savitzky-Golay derivative over ``smoothing_s`` (a filter's frame-to-frame jitter
    at 480 Hz would swamp the closing movement otherwise). "Still" is a speed under the trial's median
    (most of a trial is spent still) plus ``still_fraction`` of the way to its peak. The hold is the longest
    still stretch while the hand is more than half its way from the start; the movement ends where it starts. Onset: the
    last frame before the hand is halfway whose distance from the starting posture is within
    ``onset_fraction`` of the largest distance. ``closing_only`` starts instead at the slowest instant
    between onset and hold, the pause between opening (preshape) and closing.
    """
    n = len(angles)
    if n < 3:
        return MovementWindow(0, max(n - 1, 0))
    window = min(n if n % 2 else n - 1, 2 * max(2, round(0.5 * smoothing_s * rate_hz)) + 1)
    if window > 3:
        speed = np.linalg.norm(savgol_filter(angles, window, 2, deriv=1, axis=0), axis=1) * rate_hz
    else:
        speed = np.linalg.norm(np.gradient(angles, axis=0), axis=1) * rate_hz
    start = angles[: max(1, round(0.2 * rate_hz))].mean(axis=0)
    distance = np.linalg.norm(angles - start, axis=1)
    peak_distance = distance.max()
    if peak_distance <= _NO_MOVEMENT_RAD:  # one posture held throughout (the rest is rounding)
        return MovementWindow(0, n - 1)
    halfway = int(np.argmax(distance > 0.5 * peak_distance))
    near = np.flatnonzero(distance[:halfway] <= onset_fraction * peak_distance)
    onset = int(near[-1]) if len(near) else 0  # a filter's start-up transient is skipped
    floor = np.median(speed)
    away = distance[halfway:] > 0.5 * peak_distance  # not the rest after the release
    still = away & (speed[halfway:] < floor + still_fraction * (speed.max() - floor))
    edges = np.flatnonzero(np.diff(np.r_[0, still.astype(np.int8), 0]))
    runs = edges.reshape(-1, 2)  # [start, stop) of each still stretch after halfway
    if len(runs):
        longest = runs[np.argmax(runs[:, 1] - runs[:, 0])]
        end = halfway + int(longest[0])
    else:
        end = int(np.argmax(distance))
    end = max(end, onset)
    if closing_only and end - onset > 2:
        inner = speed[onset + 1 : end]
        # The first of the slowest instants: a held glove's speed is zero up to the rounding of the filter's
        # coefficients, which differs between BLAS kernels, so speeds that close are one value.
        slowest = np.flatnonzero(inner <= inner.min() + 1e-9 * speed.max())[0]
        onset = onset + 1 + int(slowest)
    return MovementWindow(onset, end)


@dataclass(frozen=True)
class MovementPostures:
    """The postures of every usable movement, and the trials too short to give ``frames_per_movement``."""

    frame: pd.DataFrame  # identity columns, label, step (0..N-1), the joints
    too_short: tuple[tuple[tuple, int], ...]  # ((subject, session, trial), usable frames) per skipped trial

    def describe_skipped(self, frames_per_movement: int) -> str:
        if not self.too_short:
            return ""
        shown = ", ".join(f"{s}/{ses}/{t} ({n})" for (s, ses, t), n in self.too_short[:5])
        more = f" and {len(self.too_short) - 5} more" if len(self.too_short) > 5 else ""
        return (
            f"{len(self.too_short)} trial(s) with fewer than {frames_per_movement} usable frames skipped: {shown}{more}"
        )


def movement_postures(
    joint_angles: pd.DataFrame,
    trials: pd.DataFrame,
    joints: tuple[str, ...],
    *,
    frames_per_movement: int = 20,
    closing_only: bool = False,
    exclude_labels: tuple[str, ...] = (),
    where: str = "postures",
) -> MovementPostures:
    """``frames_per_movement`` postures per trial over ``joints``; ``where`` names the analysis in errors."""
    missing = [j for j in joints if j not in joint_angles.columns]
    if missing:
        raise InputError(f"{where}: joint_angles has no column(s) {', '.join(missing)}")
    keys = ["subject", "session", "trial"]
    info = trials.set_index(keys)
    pieces, too_short = [], []
    for key, frame in joint_angles.groupby(keys, sort=True):
        label = info["label"].get(key) if "label" in info.columns else None
        label = None if label is None or (isinstance(label, float) and np.isnan(label)) else str(label)
        if label in exclude_labels:
            continue
        frame = frame.sort_values("frame")
        values = frame[list(joints)].to_numpy(dtype=float)
        good = np.all(np.isfinite(values), axis=1)
        if "pose_unobserved" in frame.columns:
            good &= ~frame["pose_unobserved"].to_numpy(dtype=bool)
        if good.sum() < frames_per_movement:
            too_short.append((key, int(good.sum())))
            continue
        values, times = values[good], frame["time_s"].to_numpy()[good]
        rate = 1.0 / np.median(np.diff(times)) if len(times) > 1 else 1.0
        window = movement_window(values, rate, closing_only=closing_only)
        rows = np.unique(np.round(np.linspace(window.onset, window.end, frames_per_movement)).astype(int))
        if len(rows) < frames_per_movement:  # a movement shorter than N frames: take N consecutive ones
            first = min(window.onset, len(values) - frames_per_movement)
            rows = np.arange(first, first + frames_per_movement)
        piece = pd.DataFrame(values[rows], columns=list(joints))
        piece.insert(0, "step", np.arange(frames_per_movement, dtype=np.int64))
        piece.insert(0, "label", label if label is not None else "")
        piece.insert(0, "frame", frame["frame"].to_numpy()[good][rows].astype(np.int64))
        for position, name in enumerate(keys):
            piece.insert(position, name, key[position])
        pieces.append(piece)
    if not pieces:
        lengths = ", ".join(f"{s}/{ses}/{t}: {n}" for (s, ses, t), n in too_short[:8]) or "no trials"
        raise InputError(
            f"{where}: no movement with {frames_per_movement} usable frames (usable frames per trial: {lengths})",
            hint=f"lower {where}'s frames_per_movement",
        )
    return MovementPostures(pd.concat(pieces, ignore_index=True), tuple(too_short))
