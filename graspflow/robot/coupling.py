"""Joints that move together: hinge postures as a linear function of a hand's independent coordinates.

A coupled hand (the iCub's distal phalanges, its ring and little fingers; a soft finger's segments in free
motion) has fewer coordinates than hinges: ``q = offset + matrix @ z``, one coordinate per leader joint.
Couplings come from the model's joint equality constraints (MuJoCo's ``polycoef``, linear terms only)
and from the registry for mechanics a model does not constrain (a soft finger bends under contact).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from graspflow.errors import InputError


@dataclass(frozen=True)
class Coupling:
    joints: tuple[str, ...]
    leaders: np.ndarray  # (n_coords,) position in ``joints`` of each coordinate's joint
    matrix: np.ndarray  # (n_joints, n_coords)
    offset: np.ndarray  # (n_joints,)
    lower: np.ndarray  # (n_coords,) the coordinate range that keeps every joint it moves in its limits
    upper: np.ndarray

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(self.joints[k] for k in self.leaders)

    @property
    def is_identity(self) -> bool:
        return len(self.leaders) == len(self.joints)

    def joint_values(self, z: np.ndarray) -> np.ndarray:
        """Hinge values (..., n_joints) of coordinates (..., n_coords)."""
        if self.is_identity:  # no joint follows another: the coordinates are the hinges
            return np.array(z, dtype=float)
        return self.offset + np.asarray(z) @ self.matrix.T

    def coordinate_values(self, q: np.ndarray) -> np.ndarray:
        """The coordinates of hinge values: the leaders' values."""
        return np.asarray(q)[..., self.leaders]

    def enforce(self, q: np.ndarray) -> np.ndarray:
        """Hinge values that obey the couplings: the followers recomputed from their (clipped) leaders."""
        return self.joint_values(np.clip(self.coordinate_values(q), self.lower, self.upper))

    def moved_by(self, joint_indices: np.ndarray) -> np.ndarray:
        """Coordinates that move any of the given joints."""
        return np.flatnonzero(np.any(self.matrix[np.asarray(joint_indices, dtype=np.int64)] != 0.0, axis=0))


def coupling_of(
    model: mujoco.MjModel,
    joints: tuple[str, ...],
    lower: np.ndarray,
    upper: np.ndarray,
    declared: Mapping[str, Mapping[str, float]],
    hand: str,
) -> Coupling:
    """The couplings of a model's hinges ``joints``: its active joint equalities plus ``declared``
    (follower -> {leader: ratio}), followers of followers resolved to their first leader."""
    position = {name: k for k, name in enumerate(joints)}
    follows: dict[int, tuple[int | None, float, float]] = {}  # follower -> (leader, offset, ratio)
    for eq in range(model.neq):
        if model.eq_type[eq] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[eq]:
            continue
        first, second = model.joint(int(model.eq_obj1id[eq])).name, None
        if model.eq_obj2id[eq] >= 0:
            second = model.joint(int(model.eq_obj2id[eq])).name
        if first not in position or (second is not None and second not in position):
            raise InputError(f"map: hand {hand}: a joint equality couples a joint that is not a hinge ({first})")
        coef = model.eq_data[eq, :5]
        if np.any(np.abs(coef[2:]) > 1e-12):
            raise InputError(f"map: hand {hand}: the equality on {first} is not linear (polycoef {coef.tolist()})")
        # MuJoCo's joint equality: q1 - q1_0 = c0 + c1 (q2 - q2_0), with the joints' reference values q_0.
        q1_0 = model.qpos0[model.jnt_qposadr[model.eq_obj1id[eq]]]
        if second is None:
            follows[position[first]] = (None, q1_0 + coef[0], 0.0)
            continue
        q2_0 = model.qpos0[model.jnt_qposadr[model.eq_obj2id[eq]]]
        follows[position[first]] = (position[second], q1_0 + coef[0] - coef[1] * q2_0, float(coef[1]))
    for follower, terms in declared.items():
        if len(terms) != 1:
            raise InputError(f"map: hand {hand}: coupling of {follower} must name one leader joint")
        ((leader, ratio),) = terms.items()
        for name in (follower, leader):
            if name not in position:
                raise InputError(f"map: hand {hand}: a coupling names {name!r}, which the model lacks")
        follows[position[follower]] = (position[leader], 0.0, float(ratio))

    def resolve(k: int, depth: int = 0) -> tuple[int | None, float, float]:
        """(leader, offset, ratio) of joint k in terms of a joint that follows none."""
        if k not in follows:
            return k, 0.0, 1.0
        if depth > len(joints):
            raise InputError(f"map: hand {hand}: its couplings form a loop through {joints[k]}")
        leader, offset, ratio = follows[k]
        if leader is None:
            return None, offset, 0.0
        root, root_offset, root_ratio = resolve(leader, depth + 1)
        return root, offset + ratio * root_offset, ratio * root_ratio

    leaders = np.array([k for k in range(len(joints)) if k not in follows], dtype=np.int64)
    column = {int(k): c for c, k in enumerate(leaders)}
    matrix = np.zeros((len(joints), len(leaders)))
    offset = np.zeros(len(joints))
    for k in range(len(joints)):
        root, off, ratio = resolve(k)
        offset[k] = off
        if root is not None:
            matrix[k, column[root]] = ratio
    z_lower, z_upper = np.full(len(leaders), -np.inf), np.full(len(leaders), np.inf)
    for k in range(len(joints)):
        for c in np.flatnonzero(matrix[k]):
            ends = np.sort((np.array([lower[k], upper[k]]) - offset[k]) / matrix[k, c])
            z_lower[c], z_upper[c] = max(z_lower[c], ends[0]), min(z_upper[c], ends[1])
    if np.any(z_lower > z_upper + 1e-12):
        bad = joints[int(leaders[np.argmax(z_lower - z_upper)])]
        raise InputError(f"map: hand {hand}: the joints coupled to {bad} have no common range")
    return Coupling(joints, leaders, matrix, offset, z_lower, z_upper)
