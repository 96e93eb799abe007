"""Grades of a grasp by its weakest pull-out force (the kinaesthetic paper's Table II).

The kinaesthetic paper grades its iCub grasps 1 to 4 and reports the median force that pulled the object out at each
grade: 4.9, 15.8, 51.6 and 92.4 N. The bands between grades are the geometric midpoints of those
medians (8.8, 28.6, 69.0 N), times a per-hand force scale (a hand much stronger or weaker than the
iCub is graded on its own scale). A grasp that does not lift the object is grade 0.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

TABLE_II_MEDIANS_N = (4.9, 15.8, 51.6, 92.4)
GRADE_BANDS_N = tuple(float(np.sqrt(a * b)) for a, b in pairwise(TABLE_II_MEDIANS_N))


def grade(lifted: bool, weakest_force_n: float, force_scale: float = 1.0) -> int:
    """0 if not lifted, else 1-4 by the weakest direction's slip force against the scaled bands."""
    if not lifted:
        return 0
    return 1 + int(np.searchsorted(np.asarray(GRADE_BANDS_N) * force_scale, weakest_force_n, side="right"))
