"""BVH motion files (Biovision hierarchy), as glove and inertial mocap suits export them.

Read with the ``bvh`` package: it returns each channel's values as written. (bvhio, also on PyPI and
maintained, turns the channels into single-precision quaternions, so the angles would come back altered
and re-expressed.) A channel is named ``<joint>.<channel>``, e.g. ``RightHandIndex1.Zrotation``; rotation
channels are in degrees, as the format defines.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError

# Rotations in degrees and positions in the file's length unit: a million of either is no motion.
MAX_CHANNEL_VALUE = 1e6


@dataclass(frozen=True)
class BvhMotion:
    channels: pd.DataFrame  # one column per "<joint>.<channel>", one row per frame
    frame_time_s: float


def read_bvh(path: str | Path) -> BvhMotion:
    from bvh import Bvh

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        motion = Bvh(text)
        if "HIERARCHY" not in text or "MOTION" not in text:
            raise ValueError("no HIERARCHY and MOTION sections")
        frame_time = float(motion.frame_time)
        columns = {}
        joints = motion.get_joints_names()
        repeated = sorted({joint for joint in joints if joints.count(joint) > 1})
        if repeated:
            raise InputError(f"{path}: the BVH hierarchy names joint {repeated[0]!r} more than once")
        for joint in joints:
            names = motion.joint_channels(joint)
            if names:
                values = np.asarray(motion.frames_joint_channels(joint, names), dtype=np.float64)
                for k, channel in enumerate(names):
                    columns[f"{joint}.{channel}"] = values[:, k]
    except (OSError, UnicodeDecodeError, ValueError, IndexError, LookupError, AttributeError) as exc:
        raise InputError(
            f"{path}: not a readable BVH file ({' '.join(str(exc).split()) or type(exc).__name__})"
        ) from exc
    if not columns:
        raise InputError(f"{path}: the BVH hierarchy has no channels")
    lengths = {len(v) for v in columns.values()}
    if len(lengths) != 1 or lengths.pop() != motion.nframes:
        raise InputError(f"{path}: the BVH motion has rows of the wrong length (Frames: {motion.nframes})")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise InputError(f"{path}: BVH 'Frame Time' must be positive, got {frame_time}")
    for name, values in columns.items():
        bad = np.flatnonzero(~(np.abs(values) <= MAX_CHANNEL_VALUE))
        if bad.size:
            raise InputError(
                f"{path}: channel {name} is {values[bad[0]]:g} at frame {bad[0]}: not a value a motion capture "
                f"records (BVH has no gaps; beyond {MAX_CHANNEL_VALUE:g} is corrupt)"
            )
    return BvhMotion(pd.DataFrame(columns), frame_time)
