"""Repeated trials: seeded approach jitter, success rates with Wilson intervals, the sweeps table."""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd

from graspflow.sim.physics import command
from graspflow.sim.scene import TABLE_TOP_Z, ObjectSpec

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson's score interval for a binomial proportion (Wilson 1927); (0, 1) without trials."""
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z / denominator * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials))
    return max(0.0, centre - half), min(1.0, centre + half)


def jitter_rng(seed: int, *names: str, sample: int) -> np.random.Generator:
    """A generator fixed by the config's seed, the trial's names and its sample index, so that a trial's
    jitter does not depend on which other trials run or in which order."""
    return np.random.default_rng([seed, sample, *(zlib.crc32(name.encode()) for name in names)])


def jitter_approach(
    rotation: np.ndarray,
    origin: np.ndarray,
    obj: ObjectSpec,
    rng: np.random.Generator,
    position_m: float,
    angle_deg: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The palm pose turned about the object's vertical axis by an angle uniform in +-``angle_deg`` and
    shifted by a vector uniform in a ball of radius ``position_m``; returns the pose, the shift and the turn."""
    turn = np.deg2rad(angle_deg) * rng.uniform(-1.0, 1.0)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    shift = direction * position_m * rng.uniform() ** (1.0 / 3.0)
    c, s = np.cos(turn), np.sin(turn)
    about_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([0.0, 0.0, TABLE_TOP_Z + obj.half_height()])
    return command(about_z @ rotation), command(centre + about_z @ (origin - centre) + shift), shift, float(turn)


def sweep_table(grasps: pd.DataFrame) -> pd.DataFrame:
    """Success rates of the sweep trials per hand, object, mode, swept variable and value, with Wilson 95 %
    intervals and the weakest slip force's median and range over the jitter samples."""
    trials = grasps[grasps["sweep"] != ""]
    rows = []
    keys = ["hand", "object", "mode", "k", "sweep"]
    for key, group in trials.groupby(keys, sort=False):
        column = "mu" if key[-1] == "friction" else "mass_kg"
        for value, runs in group.groupby(column, sort=True):
            successes, count = int(runs["success"].sum()), len(runs)
            low, high = wilson_interval(successes, count)
            slip = runs["weakest_slip_n"].to_numpy(float)
            rows.append(
                {
                    **dict(zip(keys, key, strict=True)),
                    "value": float(value),
                    "trials": count,
                    "successes": successes,
                    "success_rate": successes / count,
                    "wilson_low": low,
                    "wilson_high": high,
                    "lifted_rate": float(runs["lifted"].mean()),
                    "weakest_slip_median_n": float(np.median(slip)),
                    "weakest_slip_min_n": float(slip.min()),
                    "weakest_slip_max_n": float(slip.max()),
                }
            )
    return pd.DataFrame(rows)
