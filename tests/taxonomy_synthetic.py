"""Labelled grasp movements with the structure of real glove recordings, for the taxonomy's readings.

Every class closes from an open hand to its own final posture; the final postures of one class vary
within a few directions (objects, trials), and all postures lie near a low-dimensional subspace of the
joints (postural synergies), so that classes overlap as in real data. Each joint follows the closing with
its own timing (curved paths) and the sensors add white noise.
"""

from __future__ import annotations

import numpy as np


def synergy_grasps(
    seed: int = 0,
    classes: int = 6,
    movements: int = 20,
    joints: int = 18,
    frames: int = 20,
    synergies: int = 6,
    separation_deg: float = 20.0,
    within_deg: float = 8.0,
    within_directions: int = 2,
    start_deg: float = 3.0,
    timing: float = 1.2,
    noise_deg: float = 0.5,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Postures (classes * movements * frames, joints) in radians, their class and their movement."""
    rng = np.random.default_rng(seed)
    rad = np.deg2rad
    mixing = np.linalg.qr(rng.standard_normal((joints, synergies)))[0]
    open_hand = np.full(joints, rad(10.0))
    finals = open_hand + rad(40.0) + (mixing @ (rad(separation_deg) * rng.standard_normal((synergies, classes)))).T
    spread = [
        mixing @ np.linalg.qr(rng.standard_normal((synergies, within_directions)))[0] * rad(within_deg)
        for _ in range(classes)
    ]
    phase = np.linspace(0.0, 1.0, frames)
    postures, labels, groups = [], [], []
    for c in range(classes):
        for _ in range(movements):
            final = finals[c] + spread[c] @ rng.standard_normal(within_directions)
            start = open_hand + rad(start_deg) * rng.standard_normal(joints)
            exponents = np.exp(rng.uniform(-np.log(timing), np.log(timing), joints))
            progress = phase[:, None] ** exponents[None, :]
            postures.append(start + progress * (final - start) + rad(noise_deg) * rng.standard_normal((frames, joints)))
            labels.append(np.full(frames, c))
            groups.append(np.full(frames, len(groups)))
    return np.vstack(postures), np.concatenate(labels), np.concatenate(groups)
