"""OpenPose-21 hand keypoints (ContactPose) as points of the hand model."""

from __future__ import annotations

import numpy as np

from graspflow.hand.joints import OPENPOSE21
from graspflow.hand.model import HandGeometry, PointLayout

_SEGMENT_OF = {"wrist": "palm"}
for _digit, _chain in {
    "thumb": ("thumb_metacarpal", "thumb_proximal", "thumb_distal", "thumb_distal"),
    **{
        d: (f"{d}_proximal", f"{d}_middle", f"{d}_distal", f"{d}_distal") for d in ("index", "middle", "ring", "little")
    },
}.items():
    for _k, _segment in enumerate(_chain, start=1):
        _SEGMENT_OF[f"{_digit}_{_k}"] = _segment


def keypoint_layout(geometry: HandGeometry) -> PointLayout:
    """OpenPose-21 keypoints as points of the model: joint centres, and tips at the distal bones' ends."""
    offsets = np.zeros((len(OPENPOSE21), 3))
    for k, name in enumerate(OPENPOSE21):
        if name.endswith("_4"):
            offsets[k, 0] = geometry.lengths[_SEGMENT_OF[name]]
    # The wrist and the digits' base joint centres do not move with the finger angles (ring and little
    # only slightly, with their CMC): together they fix the palm pose.
    palm_fixed = ("wrist", "thumb_1", "index_1", "middle_1", "ring_1", "little_1")
    return PointLayout(
        "openpose21",
        OPENPOSE21,
        tuple(_SEGMENT_OF[n] for n in OPENPOSE21),
        offsets,
        (None,) * len(OPENPOSE21),
        tuple(n in palm_fixed for n in OPENPOSE21),
    )
