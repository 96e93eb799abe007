"""Markers on the lab hand's skin: placement, soft-tissue artifact, measurement noise and occlusions.

The skin model is the lab's own (the fit stage must not be able to invert it exactly): a marker near
a joint slides over the bone as a nonlinear function of that joint's flexion angle theta,
``d = a * ((1 - cos theta), 0, 0.35 sin^2 theta)`` in the marker segment's frame, with a per-subject,
per-marker amplitude ``a`` around a few millimetres at full flexion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspflow.hand.joints import GABICCINI26
from graspflow.lab.anatomy import LONG_FINGERS, LabHand, transform_points


@dataclass(frozen=True)
class LabMarker:
    name: str
    segment: str
    along: float  # fraction of the segment length from its joint centre (palm/forearm: metres)
    lateral_m: float  # along local y
    dorsal_m: float  # along local z: bone half-thickness plus marker base
    sta_joint: str | None  # joint whose flexion moves the skin under this marker
    occlusion_weight: float  # relative chance of being hidden (thumb and ulnar side highest)


def lab_marker_layout(hand: LabHand) -> tuple[LabMarker, ...]:
    """The 27 markers of the lab protocol (as many as the multimodal paper's 27 x 3 hand vector)."""
    length = hand.hand_length_m
    markers = [
        LabMarker("forearm_radial", "forearm", -0.015, 0.028, 0.004, "wrist_flex", 0.4),
        LabMarker("forearm_ulnar", "forearm", -0.015, -0.028, 0.006, "wrist_flex", 0.4),
        LabMarker("forearm_dorsal", "forearm", -0.080, 0.000, 0.026, None, 0.4),
        LabMarker("palm_index_base", "palm", 0.14 * length, 0.075 * length, 0.016, None, 0.4),
        LabMarker("palm_middle_shaft", "palm", 0.30 * length, 0.000, 0.017, None, 0.4),
    ]
    for digit in ("index", "middle"):
        mcp = hand.segment(f"{digit}_proximal").origin
        markers.append(LabMarker(f"{digit}_knuckle", "palm", mcp[0], mcp[1], 0.012, f"{digit}_mcp_flex", 0.6))
    for digit in ("ring", "little"):
        weight = 1.2 if digit == "ring" else 1.5
        markers += [
            LabMarker(f"{digit}_metacarpal", f"{digit}_metacarpal", 0.5, 0.0, 0.014, None, weight),
            LabMarker(f"{digit}_knuckle", f"{digit}_metacarpal", 1.0, 0.0, 0.012, f"{digit}_mcp_flex", weight),
        ]
    for digit in LONG_FINGERS:
        weight = {"index": 1.0, "middle": 1.0, "ring": 1.2, "little": 1.5}[digit]
        markers += [
            LabMarker(f"{digit}_proximal", f"{digit}_proximal", 0.5, 0.0, 0.009, None, weight),
            LabMarker(f"{digit}_middle", f"{digit}_middle", 0.5, 0.0, 0.008, f"{digit}_pip_flex", weight),
            LabMarker(f"{digit}_nail", f"{digit}_distal", 0.6, 0.0, 0.007, None, 1.5 * weight),
        ]
    # Two markers on the thumb metacarpal (dorsal and on its radial side) make its axial rotation
    # observable; one marker per thumb segment leaves CMC rotation and MCP abduction confounded.
    markers += [
        LabMarker("thumb_metacarpal_side", "thumb_metacarpal", 0.45, 0.011, 0.004, None, 2.5),
        LabMarker("thumb_metacarpal", "thumb_metacarpal", 0.55, 0.0, 0.012, None, 2.5),
        LabMarker("thumb_proximal", "thumb_proximal", 0.5, 0.0, 0.009, "thumb_mcp_flex", 2.5),
        LabMarker("thumb_nail", "thumb_distal", 0.6, 0.0, 0.007, None, 2.5),
    ]
    return tuple(markers)


@dataclass(frozen=True)
class SkinParameters:
    """A subject's marker placement errors and soft-tissue amplitudes."""

    placement_error_m: np.ndarray  # (n_markers, 3)
    sta_amplitude_m: np.ndarray  # (n_markers,), zero for markers away from joints


def sample_skin(
    markers: tuple[LabMarker, ...], rng: np.random.Generator, *, sta_mm: float, placement_mm: float = 1.5
) -> SkinParameters:
    placement = rng.normal(0.0, placement_mm / 1000.0, (len(markers), 3))
    amplitude = np.array([sta_mm / 1000.0 * rng.uniform(0.7, 1.3) if m.sta_joint else 0.0 for m in markers])
    return SkinParameters(placement, amplitude)


def soft_tissue_displacement(theta: np.ndarray, amplitude_m: float) -> np.ndarray:
    """Skin displacement (n, 3) in the marker segment's frame for flexion angles theta (n,)."""
    return amplitude_m * np.stack([1.0 - np.cos(theta), np.zeros_like(theta), 0.35 * np.sin(theta) ** 2], axis=1)


def marker_positions(
    hand: LabHand,
    markers: tuple[LabMarker, ...],
    skin: SkinParameters,
    world: dict[str, np.ndarray],
    angles: np.ndarray,
    *,
    with_sta: bool = True,
) -> np.ndarray:
    """True marker positions (n, n_markers, 3) in metres, before noise and occlusion."""
    index = {name: k for k, name in enumerate(GABICCINI26)}
    out = np.empty((angles.shape[0], len(markers), 3))
    for k, marker in enumerate(markers):
        seg = hand.segment(marker.segment)
        along = marker.along * seg.length if marker.segment not in ("palm", "forearm") else marker.along
        local = np.array([along, marker.lateral_m, marker.dorsal_m]) + skin.placement_error_m[k]
        local = np.broadcast_to(local, (angles.shape[0], 3))
        if with_sta and marker.sta_joint:
            local = local + soft_tissue_displacement(angles[:, index[marker.sta_joint]], skin.sta_amplitude_m[k])
        out[:, k] = transform_points(world[marker.segment], local)
    return out


def occlusion_mask(
    markers: tuple[LabMarker, ...],
    closure: np.ndarray,
    rng: np.random.Generator,
    *,
    fraction: float,
    mean_gap_frames: float,
) -> np.ndarray:
    """Boolean (n_frames, n_markers) mask of hidden samples.

    Gaps start at random with a rate that grows with the marker's weight and with hand closure
    (0 = rest, 1 = fully closed: thumb and ulnar markers disappear behind the fingers), and last a
    geometric number of frames. Rates are scaled so that the expected hidden fraction is ``fraction``.
    """
    n = closure.shape[0]
    weights = np.array([m.occlusion_weight for m in markers])[None, :] * (1.0 + 3.0 * closure[:, None])
    weights /= weights.mean()
    target = np.clip(fraction * weights, 0.0, 0.95)
    # A gap start rate p with mean length g hides about 1 - exp(-p g) of the samples.
    rate = -np.log1p(-target) / mean_gap_frames
    starts = np.argwhere(rng.random(weights.shape) < rate)
    lengths = rng.geometric(1.0 / mean_gap_frames, size=len(starts))
    edges = np.zeros((n + 1, len(markers)), dtype=np.int32)
    np.add.at(edges, (starts[:, 0], starts[:, 1]), 1)
    np.add.at(edges, (np.minimum(starts[:, 0] + lengths, n), starts[:, 1]), -1)
    return np.cumsum(edges[:-1], axis=0) > 0
