"""Smooth movements: minimum-jerk profiles and the timeline of one imagined grasp (the eigenspaces paper, section 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """Flash and Hogan's minimum-jerk position profile on s in [0, 1] (clipped outside)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


@dataclass(frozen=True)
class GraspTimeline:
    """Phase boundaries of one interval, in seconds from the interval's start.

    picture shown [0, picture_s); reaction; preshape (rest -> open version of the grasp);
    closure (open -> final posture); hold; release (final -> rest); rest until the interval ends.
    """

    preshape_start: float
    closure_start: float
    hold_start: float
    release_start: float
    rest_start: float

    @classmethod
    def sample(cls, rng: np.random.Generator, picture_s: float, interval_s: float) -> GraspTimeline:
        preshape = picture_s + rng.uniform(0.30, 0.60)  # reaction time after the picture disappears
        closure = preshape + rng.uniform(0.45, 0.70)
        hold = closure + rng.uniform(0.50, 0.80)
        release = hold + rng.uniform(1.5, 2.5)
        rest = release + rng.uniform(0.8, 1.1)
        if rest > interval_s - 0.5:
            raise ValueError(f"interval of {interval_s} s is too short for a grasp after a {picture_s} s picture")
        return cls(preshape, closure, hold, release, rest)

    def trajectory(self, t: np.ndarray, rest: np.ndarray, entry: np.ndarray, final: np.ndarray) -> np.ndarray:
        """Joint angles (len(t), n) of the interval: rest -> entry (preshape) -> final (closure, hold) -> rest."""
        a = blend(t, self.preshape_start, self.closure_start)[:, None]
        b = blend(t, self.closure_start, self.hold_start)[:, None]
        c = blend(t, self.release_start, self.rest_start)[:, None]
        return rest + a * (entry - rest) + b * (final - entry) + c * (rest - final)

    def phases(self, t: np.ndarray) -> np.ndarray:
        """Phase index per time: 0 picture/rest-before, 1 preshape, 2 closure, 3 hold, 4 release, 5 rest."""
        edges = np.array(
            [self.preshape_start, self.closure_start, self.hold_start, self.release_start, self.rest_start]
        )
        return np.searchsorted(edges, t, side="right")


PHASE_NAMES = ("before", "preshape", "closure", "hold", "release", "rest")


def blend(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """0 before ``start``, 1 after ``end``, minimum-jerk in between."""
    return minimum_jerk((t - start) / (end - start))
