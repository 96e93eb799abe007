"""Dataset 3: kinaesthetic demonstrations of picking a cuboid with a 9-joint iCub hand (the kinaesthetic paper)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.hand.joints import ICUB9, ICUB_FINGERS, ICUB_TAXELS_PER_FINGERTIP
from graspflow.lab.config import ICubLab
from graspflow.lab.movement import minimum_jerk

# Encoder ranges of the iCub hand in degrees (joints 7-15).
ICUB_RANGE_DEG = np.array([[0, 60], [10, 90], [0, 90], [0, 180], [0, 90], [0, 180], [0, 90], [0, 180], [0, 250]], float)
HOME_DEG = np.array([20, 80, 12, 45, 30, 55, 35, 55, 0], float)
# Postural primitives of the cuboid grasp (degrees per unit activation): close all, oppose the thumb,
# curl the distal joints. They are the ground truth the SVD of the kinaesthetic paper should recover.
PRIMITIVES_DEG = np.array(
    [
        [5, 0, 25, 40, 30, 50, 30, 50, 90],
        [-10, -30, 20, 10, -5, 0, 0, 0, 10],
        [0, 0, 5, 40, 5, 40, 5, 40, 40],
    ],
    float,
)
_FINGER_OF_TIP = {"thumb": 3, "index": 5, "middle": 7, "ring": 8, "little": 8}  # encoder driving each tip


@dataclass(frozen=True)
class Demonstration:
    number: int
    encoders_deg: np.ndarray  # (n, 9) with noise
    taxels: np.ndarray  # (n, 5, 12)
    contact: np.ndarray  # (n,) bool
    truth: pd.DataFrame


def simulate_demonstrations(cfg: ICubLab, rng: np.random.Generator) -> list[Demonstration]:
    primitives = PRIMITIVES_DEG[: cfg.primitives]
    demos = []
    for number in range(1, cfg.demonstrations + 1):
        n = int(rng.integers(cfg.min_samples, cfg.max_samples + 1))
        reach = int(rng.integers(12, 22))  # stationary while the arm reaches the cuboid
        retract = int(rng.integers(12, 22))  # stationary while it returns home
        motion = n - reach - retract
        close_end = reach + int(0.35 * motion)
        open_start = reach + int(0.75 * motion)
        s = np.arange(n, dtype=float)
        closing = minimum_jerk((s - reach) / (close_end - reach)) - minimum_jerk(
            (s - open_start) / (n - retract - open_start)
        )
        # Each primitive has its own timing: the thumb opposes early, the distal joints curl late.
        lags = np.array([0.0, -0.15, 0.2])[: cfg.primitives]
        gains = rng.uniform(0.85, 1.15, cfg.primitives)
        activations = np.stack(
            [
                gains[k]
                * (
                    minimum_jerk((s - reach - lags[k] * (close_end - reach)) / (close_end - reach))
                    - minimum_jerk((s - open_start) / (n - retract - open_start))
                )
                for k in range(cfg.primitives)
            ],
            axis=1,
        )
        true = np.clip(HOME_DEG + activations @ primitives, ICUB_RANGE_DEG[:, 0], ICUB_RANGE_DEG[:, 1])
        encoders = true + rng.normal(0.0, cfg.encoder_noise_deg, true.shape)
        contact = closing > 0.6  # the fingertips touch the cuboid once the hand is mostly closed
        taxels = np.clip(rng.normal(244.0, 2.0, (n, len(ICUB_FINGERS), ICUB_TAXELS_PER_FINGERTIP)), 230, 255)
        for f, finger in enumerate(ICUB_FINGERS):
            pressure = (
                rng.uniform(20, 70)
                * contact
                * (true[:, _FINGER_OF_TIP[finger]] / true[:, _FINGER_OF_TIP[finger]].max())
            )
            taxels[:, f, :] -= pressure[:, None] * rng.uniform(0.3, 1.0, ICUB_TAXELS_PER_FINGERTIP)
        taxels = np.round(np.clip(taxels, 0, 255))
        phase = np.where(s < reach, "reach", np.where(s >= n - retract, "retract", "grasp"))
        truth = pd.DataFrame({"demonstration": number, "sample": np.arange(n), "phase": phase, "contact": contact})
        for k in range(cfg.primitives):
            truth[f"activation_{k + 1}"] = activations[:, k]
        for j, joint in enumerate(ICUB9):
            truth[joint] = np.deg2rad(true[:, j])
        demos.append(Demonstration(number, encoders, taxels, contact, truth))
    return demos
