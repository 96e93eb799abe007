"""Support points of MuJoCo geoms: the point of a geom farthest along a direction (for fingertip sites)."""

from __future__ import annotations

import mujoco
import numpy as np

_GEOM = mujoco.mjtGeom


def support_point(model: mujoco.MjModel, data: mujoco.MjData, geom: int, direction: np.ndarray) -> np.ndarray:
    """The point of ``geom`` (posed in ``data``) farthest along the unit ``direction``, world frame."""
    centre = data.geom_xpos[geom]
    rotation = data.geom_xmat[geom].reshape(3, 3)
    local = rotation.T @ direction
    size = model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind == _GEOM.mjGEOM_SPHERE:
        point = size[0] * local
    elif kind == _GEOM.mjGEOM_CAPSULE:
        point = np.array([0.0, 0.0, np.sign(local[2]) * size[1]]) + size[0] * local
    elif kind == _GEOM.mjGEOM_BOX:
        point = np.sign(local) * size
    elif kind == _GEOM.mjGEOM_CYLINDER:
        radial = np.array([local[0], local[1], 0.0])
        norm = np.linalg.norm(radial)
        radial = radial / norm * size[0] if norm > 0 else radial
        point = radial + np.array([0.0, 0.0, np.sign(local[2]) * size[1]])
    elif kind == _GEOM.mjGEOM_ELLIPSOID:
        scaled = size * local
        point = size * scaled / np.linalg.norm(scaled)
    elif kind == _GEOM.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        vertices = model.mesh_vert[start : start + count]  # in the geom's frame once compiled
        point = vertices[np.argmax(vertices @ local)]
    else:
        raise ValueError(f"geom {geom}: no support point for geom type {int(kind)}")
    return centre + rotation @ point


def collision_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    """The geoms of ``body`` that take part in contacts (visual meshes left out)."""
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    colliding = [g for g in geoms if model.geom_contype[g] or model.geom_conaffinity[g]]
    return colliding or geoms
