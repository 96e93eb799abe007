"""Grasp quality Q1 (Ferrari and Canny 1992): the largest wrench ball about the origin that the contacts
can resist with unit total normal force.

Each contact's friction cone is approximated by ``edges`` forces ``n + mu (cos a t1 + sin a t2)``, with
t1 taken from the object's frame (so that Q1 does not change when object and contacts move rigidly); the
wrenches are those forces and their torques about the object's centre divided by a length (default the
largest contact distance, so that Q1 has no unit). Q1 is the distance from the origin to the nearest
facet of the wrenches' convex hull when the origin lies strictly inside it (force closure), else 0.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def cone_edges(normal: np.ndarray, mu: float, edges: int = 8, frame: np.ndarray | None = None) -> np.ndarray:
    """(edges, 3) forces on the friction cone's surface about the unit ``normal`` (into the object); the
    first edge leans towards the object frame's x axis (its y axis for a normal along x)."""
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    axes = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
    helper = axes[:, 0] if abs(normal @ axes[:, 0]) < 0.9 else axes[:, 1]
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    angles = 2 * np.pi * np.arange(edges) / edges
    return normal + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)


def contact_wrenches(
    points, normals, mu: float, centre, length: float | None = None, edges: int = 8, frame: np.ndarray | None = None
) -> np.ndarray:
    """(n_contacts x edges, 6) wrenches: force and torque about ``centre`` over ``length``; ``frame`` is
    the object's orientation (3 x 3, world)."""
    points, centre = np.asarray(points, dtype=float), np.asarray(centre, dtype=float)
    arms = points - centre
    length = float(np.max(np.linalg.norm(arms, axis=1))) if length is None else length
    rows = []
    for arm, normal in zip(arms, normals, strict=True):
        forces = cone_edges(normal, mu, edges, frame)
        rows.append(np.hstack([forces, np.cross(arm, forces) / length]))
    return np.vstack(rows)


def hull_margin(wrenches: np.ndarray) -> float:
    """The distance from the origin to the nearest facet of the wrenches' hull; 0 if the origin is not
    strictly inside (or the hull is flat)."""
    try:
        hull = ConvexHull(np.asarray(wrenches, dtype=float))
    except (QhullError, ValueError):
        return 0.0
    offsets = hull.equations[:, -1]  # facet normal . x + offset <= 0 inside; unit normals
    return float(-offsets.max()) if np.all(offsets < 0) else 0.0


def q1(points, normals, mu: float, centre, length=None, edges: int = 8, frame: np.ndarray | None = None) -> float:
    """Ferrari-Canny Q1 of point contacts with friction ``mu`` on an object at ``centre``, oriented
    ``frame``."""
    if len(points) == 0:
        return 0.0
    return hull_margin(contact_wrenches(points, normals, mu, centre, length, edges, frame))
