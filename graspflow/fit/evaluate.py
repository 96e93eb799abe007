"""Compare fitted joint angles with ground truth (the virtual lab's), as the fit's accuracy figures."""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspflow.hand.joints import INNER_HAND_JOINTS

KEYS = ["subject", "session", "trial", "frame"]


def angle_errors_deg(fitted: pd.DataFrame, truth: pd.DataFrame, joints=INNER_HAND_JOINTS) -> pd.DataFrame:
    """Per-frame errors (degrees) of ``joints`` on the frames both tables have."""
    joined = fitted[KEYS + list(joints)].merge(truth[KEYS + list(joints)], on=KEYS, suffixes=("", "_true"))
    if joined.empty:
        raise ValueError("fitted angles and ground truth share no frame")
    errors = {j: np.rad2deg(joined[j].to_numpy() - joined[f"{j}_true"].to_numpy()) for j in joints}
    return pd.concat([joined[KEYS], pd.DataFrame(errors)], axis=1)


def rmse_deg(errors: pd.DataFrame, joints=INNER_HAND_JOINTS) -> float:
    return float(np.sqrt(np.mean(errors[list(joints)].to_numpy() ** 2)))
