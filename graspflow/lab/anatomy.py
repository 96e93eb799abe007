"""The lab's own hand: subject-specific bones and joint axes, and batched forward kinematics.

This is deliberately *not* the fit stage's model. Proportions are drawn per subject around
anthropometric means, every joint axis is tilted by a few degrees per subject, the ring and little
metacarpals turn about oblique axes, and the thumb base has a subject-specific orientation, so a fitter
has to calibrate and cannot be exact by construction. Angle meanings follow docs/hand_conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspflow.hand.joints import GABICCINI26

LONG_FINGERS = ("index", "middle", "ring", "little")

# Bone lengths as fractions of hand length (wrist crease to middle fingertip), rounded from
# anthropometric tables of adult hands (phalanx-to-hand-length ratios of about 0.25 / 0.15 / 0.10 for
# the middle finger). Rows: metacarpal (wrist centre to MCP), proximal, middle, distal phalanx.
_BONE_FRACTIONS = {
    "index": (0.470, 0.220, 0.130, 0.095),
    "middle": (0.500, 0.245, 0.150, 0.100),
    "ring": (0.465, 0.230, 0.145, 0.100),
    "little": (0.420, 0.180, 0.105, 0.090),
    "thumb": (0.250, 0.170, 0.130, 0.0),  # metacarpal, proximal, distal phalanx
}
# MCP heads across the palm (fraction of hand length, +y radial) and their depth (negative = palmar).
_MCP_Y = {"index": 0.105, "middle": 0.0, "ring": -0.095, "little": -0.180}
_MCP_Z = {"index": 0.0, "middle": 0.0, "ring": -0.006, "little": -0.015}
_CMC_X = {"ring": 0.060, "little": 0.055}  # ring/little metacarpal bases, distance from the wrist
_THUMB_CMC = (0.120, 0.085, -0.045)  # thumb CMC in the palm frame (fraction of hand length)
_CMC_AXIS_ANGLE_DEG = {"ring": 20.0, "little": 32.0}  # obliquity of the palm-arching axes w.r.t. y


@dataclass(frozen=True)
class LabSegment:
    """One rigid segment of the lab hand: where its proximal joint sits and how it turns.

    ``origin`` is the joint centre in the parent frame, ``rotation`` the fixed orientation of the joint
    frame in the parent frame, ``joints`` the (name, unit axis) rotations applied in order, ``length``
    the distance from the joint centre to the distal end along local ``x``.
    """

    name: str
    parent: str | None
    origin: np.ndarray
    rotation: np.ndarray
    joints: tuple[tuple[str, np.ndarray], ...]
    length: float


@dataclass(frozen=True)
class LabHand:
    """A subject's hand: hand length and the segment tree in parent-before-child order."""

    subject: str
    hand_length_m: float
    segments: tuple[LabSegment, ...]

    def segment(self, name: str) -> LabSegment:
        for seg in self.segments:
            if seg.name == name:
                return seg
        raise KeyError(name)


def rotation_matrices(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: rotations by ``angle`` (n,) about the unit ``axis`` (3,), shape (n, 3, 3)."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    out = np.empty((*angle.shape, 3, 3))
    out[..., 0, 0] = c + x * x * t
    out[..., 0, 1] = x * y * t - z * s
    out[..., 0, 2] = x * z * t + y * s
    out[..., 1, 0] = y * x * t + z * s
    out[..., 1, 1] = c + y * y * t
    out[..., 1, 2] = y * z * t - x * s
    out[..., 2, 0] = z * x * t - y * s
    out[..., 2, 1] = z * y * t + x * s
    out[..., 2, 2] = c + z * z * t
    return out


def _tilted(axis: np.ndarray, rng: np.random.Generator, sigma_rad: float) -> np.ndarray:
    """``axis`` tilted by a small random rotation (a subject's own joint axis)."""
    tilt = rng.normal(0.0, sigma_rad, 3)
    angle = np.linalg.norm(tilt)
    if angle == 0.0:
        return axis
    rotated = rotation_matrices(tilt / angle, np.array(angle)) @ axis
    return rotated / np.linalg.norm(rotated)


def sample_hand(
    subject: str,
    rng: np.random.Generator,
    *,
    hand_length_range_m=(0.17, 0.20),
    proportion_sd: float = 0.03,
    axis_tilt_deg: float = 3.0,
) -> LabHand:
    """Draw one subject's hand: length, proportions (each bone +-3 %), joint-axis tilts (3 deg sd)."""
    length = rng.uniform(*hand_length_range_m)
    tilt = np.deg2rad(axis_tilt_deg)
    ex, ey, ez = np.eye(3)
    identity = np.eye(3)

    def bone(digit: str, k: int) -> float:
        return _BONE_FRACTIONS[digit][k] * length * (1.0 + rng.normal(0.0, proportion_sd))

    segments = [
        LabSegment("forearm", None, np.zeros(3), identity, (), 0.25),
        LabSegment(
            "palm",
            "forearm",
            np.zeros(3),
            identity,
            (("wrist_flex", _tilted(ey, rng, tilt)), ("wrist_dev", _tilted(-ez, rng, tilt))),
            0.0,
        ),
    ]
    for digit in LONG_FINGERS:
        mcp = np.array([bone(digit, 0), _MCP_Y[digit] * length, _MCP_Z[digit] * length])
        mcp[1] += rng.normal(0.0, 0.003)
        parent = "palm"
        if digit in _CMC_X:
            cmc = np.array([_CMC_X[digit] * length, mcp[1] * 0.7, mcp[2]])
            angle = np.deg2rad(_CMC_AXIS_ANGLE_DEG[digit])
            axis = _tilted(np.array([np.sin(angle), np.cos(angle), 0.0]), rng, tilt)
            direction = (mcp - cmc) / np.linalg.norm(mcp - cmc)
            segments.append(
                LabSegment(
                    f"{digit}_metacarpal",
                    "palm",
                    cmc,
                    identity,
                    ((f"{digit}_cmc_flex", axis),),
                    float(np.linalg.norm(mcp - cmc)),
                )
            )
            mcp = direction * np.linalg.norm(mcp - cmc)  # MCP in the metacarpal frame (no rotation at zero)
            parent = f"{digit}_metacarpal"
        segments += [
            LabSegment(
                f"{digit}_proximal",
                parent,
                mcp,
                identity,
                ((f"{digit}_mcp_abd", _tilted(ez, rng, tilt)), (f"{digit}_mcp_flex", _tilted(ey, rng, tilt))),
                bone(digit, 1),
            ),
            LabSegment(
                f"{digit}_middle",
                f"{digit}_proximal",
                None,
                identity,
                ((f"{digit}_pip_flex", _tilted(ey, rng, tilt)),),
                bone(digit, 2),
            ),
            LabSegment(
                f"{digit}_distal",
                f"{digit}_middle",
                None,
                identity,
                ((f"{digit}_dip_flex", _tilted(ey, rng, tilt)),),
                bone(digit, 3),
            ),
        ]
    # Thumb base: x radial, z dorsal, turned a little palmar and distal per subject.
    base = np.column_stack([ey, -ex, ez])
    base = rotation_matrices(ex, np.array(np.deg2rad(rng.normal(-15.0, 4.0)))) @ base
    base = rotation_matrices(ez, np.array(np.deg2rad(rng.normal(10.0, 4.0)))) @ base
    segments += [
        LabSegment(
            "thumb_metacarpal",
            "palm",
            np.array(_THUMB_CMC) * length,
            base,
            (
                ("thumb_cmc_flex", _tilted(-ez, rng, tilt)),
                ("thumb_cmc_abd", _tilted(ey, rng, tilt)),
                ("thumb_cmc_rot", _tilted(ex, rng, tilt)),
            ),
            bone("thumb", 0),
        ),
        LabSegment(
            "thumb_proximal",
            "thumb_metacarpal",
            None,
            identity,
            (("thumb_mcp_abd", _tilted(ez, rng, tilt)), ("thumb_mcp_flex", _tilted(ey, rng, tilt))),
            bone("thumb", 1),
        ),
        LabSegment(
            "thumb_distal",
            "thumb_proximal",
            None,
            identity,
            (("thumb_ip_flex", _tilted(ey, rng, tilt)),),
            bone("thumb", 2),
        ),
    ]
    # A segment with origin None starts at the distal end of its parent.
    lengths = {s.name: s.length for s in segments}
    resolved = tuple(
        LabSegment(
            s.name,
            s.parent,
            np.array([lengths[s.parent], 0.0, 0.0]) if s.origin is None else s.origin,
            s.rotation,
            s.joints,
            s.length,
        )
        for s in segments
    )
    return LabHand(subject, float(length), resolved)


def forward_kinematics(hand: LabHand, angles: np.ndarray, forearm_pose: np.ndarray) -> dict[str, np.ndarray]:
    """World transforms of every segment.

    Parameters
    ----------
    angles : (n, 26) joint angles in radians, columns in ``GABICCINI26`` order
    forearm_pose : (n, 4, 4) forearm frame in the world (metres)

    Returns
    -------
    dict segment name -> (n, 4, 4) transform of the segment's joint frame in the world
    """
    index = {name: k for k, name in enumerate(GABICCINI26)}
    n = angles.shape[0]
    world: dict[str, np.ndarray] = {}
    for seg in hand.segments:
        local = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        rot = np.broadcast_to(seg.rotation, (n, 3, 3))
        for joint, axis in seg.joints:
            rot = rot @ rotation_matrices(axis, angles[:, index[joint]])
        local[:, :3, :3] = rot
        local[:, :3, 3] = seg.origin
        world[seg.name] = forearm_pose @ local if seg.parent is None else world[seg.parent] @ local
    return world


def transform_points(transforms: np.ndarray, points_local: np.ndarray) -> np.ndarray:
    """Apply (n, 4, 4) transforms to one local point (3,) or per-frame local points (n, 3)."""
    points = np.broadcast_to(points_local, (transforms.shape[0], 3))
    return np.einsum("nij,nj->ni", transforms[:, :3, :3], points) + transforms[:, :3, 3]


def keypoints_openpose21(hand: LabHand, world: dict[str, np.ndarray]) -> np.ndarray:
    """The 21 OpenPose keypoints (wrist, then CMC/MCP, ..., tip per digit) as (n, 21, 3)."""
    points = [world["palm"][:, :3, 3]]
    thumb = ("thumb_metacarpal", "thumb_proximal", "thumb_distal")
    points += [world[s][:, :3, 3] for s in thumb]
    points.append(transform_points(world["thumb_distal"], np.array([hand.segment("thumb_distal").length, 0, 0])))
    for digit in LONG_FINGERS:
        chain = (f"{digit}_proximal", f"{digit}_middle", f"{digit}_distal")
        points += [world[s][:, :3, 3] for s in chain]
        tip = np.array([hand.segment(f"{digit}_distal").length, 0.0, 0.0])
        points.append(transform_points(world[f"{digit}_distal"], tip))
    return np.stack(points, axis=1)
