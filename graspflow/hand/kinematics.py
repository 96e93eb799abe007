"""Compiled kinematics of a tree of 1-DoF joints: world frames, point positions and their Jacobian.

The tree is given as flat arrays so that the EKF can call it once per frame without Python overhead:

=============  =================  ===========================================================
name           shape              meaning
=============  =================  ===========================================================
parent         (n_joints,)        index of the parent joint, -1 for the world
kind           (n_joints,)        0 revolute, 1 prismatic
axis           (n_joints, 3)      unit axis in the joint's own frame
fixed          (n_joints, 4, 4)   parent frame -> joint frame before the joint moves
seg            (n_points,)        joint whose frame a point is attached to
offset         (n_points, 3)      point in that frame at zero soft-tissue displacement
sta_joint      (n_points,)        joint whose angle moves the skin under the point, -1 if none
sta            (n_points, 4)      soft-tissue coefficients: d = (c0 t + c1 t^2, 0, c2 t + c3 t^2)
ancestors      (n_points, n_j)    True where joint j lies on the path from the root to the point
=============  =================  ===========================================================

Joints come in topological order (a parent before its children). The kernels use explicit loops
over 3-vectors: for matrices this small, that is several times faster than numpy calls.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit


@njit(cache=True)
def _rotation(axis, angle):
    x, y, z = axis[0], axis[1], axis[2]
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    out = np.empty((3, 3))
    out[0, 0] = c + x * x * t
    out[0, 1] = x * y * t - z * s
    out[0, 2] = x * z * t + y * s
    out[1, 0] = y * x * t + z * s
    out[1, 1] = c + y * y * t
    out[1, 2] = y * z * t - x * s
    out[2, 0] = z * x * t - y * s
    out[2, 1] = z * y * t + x * s
    out[2, 2] = c + z * z * t
    return out


@njit(cache=True)
def joint_frames(q, parent, kind, axis, fixed, rot, pos, only=None):
    """Fill rot (n, 3, 3) and pos (n, 3) with every joint frame in the world, after its motion; with ``only``
    (n,) bool, just the marked joints, the others' frames being taken from rot and pos as they are."""
    n = q.shape[0]
    local_r = np.empty((3, 3))
    for j in range(n):
        if only is not None and not only[j]:
            continue
        # local = fixed[j] * motion(q_j)
        if kind[j] == 0:
            m = _rotation(axis[j], q[j])
            for a in range(3):
                for b in range(3):
                    local_r[a, b] = fixed[j, a, 0] * m[0, b] + fixed[j, a, 1] * m[1, b] + fixed[j, a, 2] * m[2, b]
            lt0, lt1, lt2 = fixed[j, 0, 3], fixed[j, 1, 3], fixed[j, 2, 3]
        else:
            for a in range(3):
                for b in range(3):
                    local_r[a, b] = fixed[j, a, b]
            lt0 = (
                fixed[j, 0, 3]
                + (fixed[j, 0, 0] * axis[j, 0] + fixed[j, 0, 1] * axis[j, 1] + fixed[j, 0, 2] * axis[j, 2]) * q[j]
            )
            lt1 = (
                fixed[j, 1, 3]
                + (fixed[j, 1, 0] * axis[j, 0] + fixed[j, 1, 1] * axis[j, 1] + fixed[j, 1, 2] * axis[j, 2]) * q[j]
            )
            lt2 = (
                fixed[j, 2, 3]
                + (fixed[j, 2, 0] * axis[j, 0] + fixed[j, 2, 1] * axis[j, 1] + fixed[j, 2, 2] * axis[j, 2]) * q[j]
            )
        p = parent[j]
        if p < 0:
            for a in range(3):
                for b in range(3):
                    rot[j, a, b] = local_r[a, b]
            pos[j, 0], pos[j, 1], pos[j, 2] = lt0, lt1, lt2
        else:
            for a in range(3):
                for b in range(3):
                    rot[j, a, b] = (
                        rot[p, a, 0] * local_r[0, b] + rot[p, a, 1] * local_r[1, b] + rot[p, a, 2] * local_r[2, b]
                    )
                pos[j, a] = pos[p, a] + rot[p, a, 0] * lt0 + rot[p, a, 1] * lt1 + rot[p, a, 2] * lt2


@njit(cache=True)
def _local_point(q, p, offset, sta_joint, sta):
    """Point p in its segment frame, with the soft-tissue displacement and its derivative."""
    x, y, z = offset[p, 0], offset[p, 1], offset[p, 2]
    dx = 0.0
    dz = 0.0
    s = sta_joint[p]
    if s >= 0:
        t = q[s]
        c = sta[p]
        x += c[0] * t + c[1] * t * t
        z += c[2] * t + c[3] * t * t
        dx = c[0] + 2.0 * c[1] * t
        dz = c[2] + 2.0 * c[3] * t
    return x, y, z, dx, dz


@njit(cache=True)
def points_and_jacobian(q, parent, kind, axis, fixed, seg, offset, sta_joint, sta, ancestors):
    """Point positions (n_points, 3) and d(positions)/dq as (3 n_points, n_joints).

    A revolute joint j contributes w_j x (p - o_j), a prismatic one its world axis w_j; a point with
    soft tissue adds R_seg d'(theta) to the column of its skin joint.
    """
    n_joints = q.shape[0]
    n_points = seg.shape[0]
    rot = np.empty((n_joints, 3, 3))
    pos = np.empty((n_joints, 3))
    joint_frames(q, parent, kind, axis, fixed, rot, pos)
    w = np.empty((n_joints, 3))
    for j in range(n_joints):
        for a in range(3):
            w[j, a] = rot[j, a, 0] * axis[j, 0] + rot[j, a, 1] * axis[j, 1] + rot[j, a, 2] * axis[j, 2]
    points = np.empty((n_points, 3))
    jac = np.zeros((3 * n_points, n_joints))
    for p in range(n_points):
        f = seg[p]
        x, y, z, dx, dz = _local_point(q, p, offset, sta_joint, sta)
        for a in range(3):
            points[p, a] = pos[f, a] + rot[f, a, 0] * x + rot[f, a, 1] * y + rot[f, a, 2] * z
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        for j in range(n_joints):
            if not ancestors[p, j]:
                continue
            if kind[j] == 0:
                rx, ry, rz = px - pos[j, 0], py - pos[j, 1], pz - pos[j, 2]
                jac[3 * p, j] = w[j, 1] * rz - w[j, 2] * ry
                jac[3 * p + 1, j] = w[j, 2] * rx - w[j, 0] * rz
                jac[3 * p + 2, j] = w[j, 0] * ry - w[j, 1] * rx
            else:
                jac[3 * p, j] = w[j, 0]
                jac[3 * p + 1, j] = w[j, 1]
                jac[3 * p + 2, j] = w[j, 2]
        s = sta_joint[p]
        if s >= 0:
            for a in range(3):
                jac[3 * p + a, s] += rot[f, a, 0] * dx + rot[f, a, 2] * dz
    return points, jac


@njit(cache=True)
def points_batch(qs, parent, kind, axis, fixed, seg, offset, sta_joint, sta):
    """Point positions (n_frames, n_points, 3) for many postures (calibration, static fits)."""
    n_frames, n_joints = qs.shape
    n_points = seg.shape[0]
    out = np.empty((n_frames, n_points, 3))
    rot = np.empty((n_joints, 3, 3))
    pos = np.empty((n_joints, 3))
    for i in range(n_frames):
        q = qs[i]
        joint_frames(q, parent, kind, axis, fixed, rot, pos)
        for p in range(n_points):
            f = seg[p]
            x, y, z, _, _ = _local_point(q, p, offset, sta_joint, sta)
            for a in range(3):
                out[i, p, a] = pos[f, a] + rot[f, a, 0] * x + rot[f, a, 1] * y + rot[f, a, 2] * z
    return out


def ancestor_mask(parent: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(n_points, n_joints) True where a joint moves a point (it is the point's joint or above it)."""
    parent, seg = np.asarray(parent, dtype=np.int64), np.asarray(seg, dtype=np.int64)
    return _ancestor_mask(parent.tobytes(), seg.tobytes()).copy()


@lru_cache(maxsize=64)
def _ancestor_mask(parent_bytes: bytes, seg_bytes: bytes) -> np.ndarray:
    # Cached by the tree's structure: a calibration rebuilds the model's arrays thousands of times.
    parent, seg = np.frombuffer(parent_bytes, dtype=np.int64), np.frombuffer(seg_bytes, dtype=np.int64)
    mask = np.zeros((len(seg), len(parent)), dtype=np.bool_)
    for p, j in enumerate(seg):
        while j >= 0:
            mask[p, j] = True
            j = parent[j]
    return mask


@njit(cache=True)
def point_frames_batch(qs, parent, kind, axis, fixed, seg):
    """Rotation (n_frames, n_points, 3, 3) of the segment frame each point is attached to."""
    n_frames, n_joints = qs.shape
    n_points = seg.shape[0]
    out = np.empty((n_frames, n_points, 3, 3))
    rot = np.empty((n_joints, 3, 3))
    pos = np.empty((n_joints, 3))
    for i in range(n_frames):
        joint_frames(qs[i], parent, kind, axis, fixed, rot, pos)
        for p in range(n_points):
            out[i, p] = rot[seg[p]]
    return out


@njit(cache=True)
def joint_frames_batch(qs, parent, kind, axis, fixed):
    """World frames of every joint for many postures: rotations (n_frames, n_joints, 3, 3), origins (.., 3)."""
    n_frames, n_joints = qs.shape
    rot = np.empty((n_frames, n_joints, 3, 3))
    pos = np.empty((n_frames, n_joints, 3))
    for i in range(n_frames):
        joint_frames(qs[i], parent, kind, axis, fixed, rot[i], pos[i])
    return rot, pos


@njit(cache=True)
def points_batch_changed(
    qs, parent, kind, axis, fixed, seg, offset, sta_joint, sta, rot_base, pos_base, changed, wanted
):
    """Positions (n_frames, n_wanted, 3) of the points ``wanted`` when only the joints marked ``changed``
    (with all their descendants) have other axes or fixed transforms than those that gave the frames
    ``rot_base``, ``pos_base`` (:func:`joint_frames_batch` of the same postures). The other joints' frames
    are taken as they are, the rest computed as :func:`points_batch` does, so the positions are the ones
    it would give: a calibration's finite differences in one bone's geometry recompute that finger only."""
    n_frames, n_joints = qs.shape
    redo = np.zeros(n_joints, dtype=np.bool_)
    for j in range(n_joints):  # parents come first
        redo[j] = changed[j] or (parent[j] >= 0 and redo[parent[j]])
    out = np.empty((n_frames, wanted.shape[0], 3))
    rot = np.empty((n_joints, 3, 3))
    pos = np.empty((n_joints, 3))
    for i in range(n_frames):
        q = qs[i]
        rot[:] = rot_base[i]
        pos[:] = pos_base[i]
        joint_frames(q, parent, kind, axis, fixed, rot, pos, redo)
        for k in range(wanted.shape[0]):
            p = wanted[k]
            f = seg[p]
            x, y, z, _, _ = _local_point(q, p, offset, sta_joint, sta)
            for a in range(3):
                out[i, k, a] = pos[f, a] + rot[f, a, 0] * x + rot[f, a, 1] * y + rot[f, a, 2] * z
    return out
