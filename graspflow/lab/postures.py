"""Grasp-closing postures straight from the lab's grasp families, without markers or a fit.

The same families and noise as the mocap data set (:mod:`graspflow.lab.mocap`): each movement closes
from its opened preshape to its object's final posture along the family's first direction, with a
per-grasp posture offset. For taxonomy benchmarks at any size and for tests that need many movements.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.hand.joints import GABICCINI26, INNER_HAND_JOINTS
from graspflow.lab.grasp_types import OBJECTS, family_coordinates, grasp_type
from graspflow.lab.movement import minimum_jerk


def closing_postures(
    movements: int,
    rng: np.random.Generator,
    *,
    frames: int = 20,
    trial_noise_deg: float = 2.0,
    jitter_deg: float = 0.3,
) -> pd.DataFrame:
    """``movements`` x ``frames`` postures: ``movement``, ``step``, ``label`` and the 24 inner-hand joints."""
    inner = [GABICCINI26.index(j) for j in INNER_HAND_JOINTS]
    s = minimum_jerk(np.linspace(0.0, 1.0, frames))[:, None]
    offset = np.deg2rad(rng.normal(0.0, 3.0, len(GABICCINI26)))  # one subject
    blocks, labels = [], []
    for _ in range(movements):
        obj = OBJECTS[rng.integers(len(OBJECTS))]
        kind = grasp_type(obj.grasp_type)
        coords = family_coordinates(obj, rng)
        noise = offset + np.deg2rad(rng.normal(0.0, trial_noise_deg, len(GABICCINI26)))
        entry, final = kind.entry_and_final(coords, noise)
        path = entry + s * (final - entry) + np.deg2rad(rng.normal(0.0, jitter_deg, (frames, len(GABICCINI26))))
        blocks.append(path[:, inner])
        labels += [obj.grasp_type] * frames
    frame = pd.DataFrame(np.vstack(blocks), columns=list(INNER_HAND_JOINTS))
    frame.insert(0, "label", labels)
    frame.insert(0, "step", np.tile(np.arange(frames), movements))
    frame.insert(0, "movement", np.repeat(np.arange(movements), frames))
    return frame
