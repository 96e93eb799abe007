"""Human fingertips from a hand model's MJCF (the fit stage's ``fit/models/<subject>.xml``).

A fingertip is the far end of its ``<digit>_distal`` capsule, expressed in the palm frame (the body
that the ``wrist_dev`` joint moves), so that neither the palm pose nor the wrist changes it.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from graspflow.errors import InputError
from graspflow.hand.mjcf import to_mjcf
from graspflow.hand.model import HandGeometry, HandModel
from graspflow.io.artifacts import announce_read
from graspflow.robot.registry import DIGITS

PALM_BODY = "wrist_dev"


class HumanHand:
    """Forward kinematics of fingertips for postures given by joint name."""

    def __init__(self, model: mujoco.MjModel, name: str):
        self.name = name
        self.model, self.data = model, mujoco.MjData(model)
        try:
            self._geoms = np.array([model.geom(f"{d}_distal").id for d in DIGITS])
            self._palm = model.body(PALM_BODY).id
        except KeyError as exc:
            raise InputError(f"{name}: not a graspflow hand model ({exc})") from None
        self._qpos = {model.joint(j).name: int(model.jnt_qposadr[j]) for j in range(model.njnt)}

    @property
    def joints(self) -> tuple[str, ...]:
        return tuple(self._qpos)

    @classmethod
    def from_file(cls, path: Path) -> HumanHand:
        announce_read(path)
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except Exception as exc:
            raise InputError(f"{path}: cannot read the hand model: {exc}") from None
        return cls(model, str(path))

    @classmethod
    def nominal(cls, hand_length_m: float) -> HumanHand:
        """graspflow's nominal hand of the given length (for synergies pooled over subjects)."""
        from graspflow.hand.keypoints import keypoint_layout

        geometry = HandGeometry.nominal(hand_length_m)
        text = to_mjcf(HandModel.create(keypoint_layout(geometry), geometry), name="nominal_hand")
        return cls(mujoco.MjModel.from_xml_string(text), f"nominal hand ({hand_length_m * 100:.1f} cm)")

    def _far_ends(self) -> np.ndarray:
        """Each distal capsule's end away from its joint (the body origin): the bone's tip."""
        m, d, g = self.model, self.data, self._geoms
        half = d.geom_xmat[g].reshape(-1, 3, 3)[:, :, 2] * m.geom_size[g, 1:2]
        plus, minus = d.geom_xpos[g] + half, d.geom_xpos[g] - half
        joint = d.xpos[m.geom_bodyid[g]]
        farther = np.linalg.norm(plus - joint, axis=1) >= np.linalg.norm(minus - joint, axis=1)
        return np.where(farther[:, None], plus, minus)

    def tips(self, angles: np.ndarray, joints: tuple[str, ...]) -> np.ndarray:
        """Fingertips (N, 5, 3) in the palm frame, digits in ``DIGITS`` order; joints not given stay 0."""
        angles = np.atleast_2d(np.asarray(angles, dtype=float))
        unknown = [j for j in joints if j not in self._qpos]
        if unknown:
            raise InputError(f"{self.name}: the hand model has no joint {unknown[0]!r}")
        address = np.array([self._qpos[j] for j in joints], dtype=np.int64)
        m, d = self.model, self.data
        out = np.empty((len(angles), len(DIGITS), 3))
        d.qpos[:] = 0.0
        for k, posture in enumerate(angles):
            d.qpos[address] = posture
            mujoco.mj_kinematics(m, d)
            ends = self._far_ends()
            rotation = d.xmat[self._palm].reshape(3, 3)
            out[k] = (ends - d.xpos[self._palm]) @ rotation
        return out
