"""A robot hand loaded for retargeting: its MuJoCo model with fingertip sites, joint limits, the
alignment of its palm frame with the human one, and the map from joint values to actuator controls.

Fingertip sites are added with ``mujoco.MjSpec`` when the hand is loaded; model files are read, never
edited. The palm frame and scale follow from the middle finger (:func:`palm_alignment`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from graspflow.errors import ConfigError, InputError
from graspflow.hand.model import HandGeometry
from graspflow.robot.coupling import coupling_of
from graspflow.robot.registry import DIGITS, HandSpec, hand_spec, locate_model
from graspflow.robot.support import collision_geoms, support_point

# The human hand the alignment is derived from: graspflow's nominal hand of 18.5 cm (hand length, wrist
# crease to middle fingertip), whose proportions come from published phalanx and metacarpal ratios.
HUMAN_HAND_LENGTH_M = 0.185


def _human_middle() -> tuple[np.ndarray, float]:
    """The nominal human middle MCP centre in the palm frame and the middle finger's length (MCP to tip)."""
    geometry = HandGeometry.nominal(HUMAN_HAND_LENGTH_M)
    length = sum(geometry.lengths[f"middle_{p}"] for p in ("proximal", "middle", "distal"))
    return np.asarray(geometry.mcp["middle"], dtype=float), float(length)


@dataclass(frozen=True)
class PalmAlignment:
    """Human palm-frame coordinates -> model frame: ``origin + scale * rotation @ p``."""

    rotation: np.ndarray  # (3, 3) columns: the human palm frame's x, y, z in the model frame
    origin: np.ndarray  # (3,) where the human wrist centre lands, model frame
    scale: float
    derivation: str

    def to_model(self, points: np.ndarray) -> np.ndarray:
        return self.origin + self.scale * np.asarray(points) @ self.rotation.T

    def to_human(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points) - self.origin) @ self.rotation / self.scale


def palm_rotation(distal, dorsal, side: str = "right") -> np.ndarray:
    """The human palm frame in the model frame: x distal, z dorsal (made orthogonal to x), y = z x x
    (radial for a right hand); a left hand's is the mirror image, y = x x z."""
    x = np.asarray(distal, dtype=float)
    x = x / np.linalg.norm(x)
    z = np.asarray(dorsal, dtype=float)
    z = z - (z @ x) * x
    if np.linalg.norm(z) < 1e-9:
        raise ConfigError("a hand's palm frame needs a dorsal direction that is not along the distal one")
    z = z / np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x) if side == "right" else np.cross(x, z), z])


def palm_alignment(rotation: np.ndarray, middle_base: np.ndarray, middle_tip: np.ndarray, scale: float | None):
    """Seat the nominal human hand on the robot: the palm axes on the robot's, the human middle MCP at the
    robot's middle-finger base joint along the distal axis and the straight human middle finger on the
    line of the robot's, and one fixed scale: the ratio of the two middle fingers' lengths (base joint to
    tip, straight), unless the registry fixes it."""
    human_mcp, human_length = _human_middle()
    robot_length = float(np.linalg.norm(middle_tip - middle_base))
    derived = robot_length / human_length
    chosen = derived if scale is None else float(scale)
    derivation = (
        f"robot middle finger {robot_length * 1000:.1f} mm / human {human_length * 1000:.1f} mm = {derived:.4f}"
        + ("" if scale is None else f"; the registry fixes {chosen:.4f}")
    )
    origin = middle_base - chosen * rotation @ human_mcp
    off_line = (middle_tip - origin) @ rotation  # the robot tip's offset from the human middle finger's line
    origin = origin + rotation @ np.array([0.0, off_line[1], off_line[2]])
    return PalmAlignment(rotation, origin, chosen, derivation)


class RobotHand:
    """One robot hand: model, tip sites in the order of ``digits``, limits of the retargeted joints."""

    def __init__(self, spec: HandSpec, mj_spec: mujoco.MjSpec):
        self.spec = spec
        self.name = spec.name
        model = _compile(spec, mj_spec)
        self.digits = tuple(d for d in DIGITS if d in spec.digits)
        rest = _rest_posture(model)
        data = mujoco.MjData(model)
        data.qpos[:] = rest
        mujoco.mj_kinematics(model, data)
        for digit in self.digits:
            body = _named(model, mujoco.mjtObj.mjOBJ_BODY, spec.digits[digit].tip_body, spec.name)
            anchor = data.xanchor[_named(model, mujoco.mjtObj.mjOBJ_JOINT, spec.digits[digit].base_joint, spec.name)]
            tip = _farthest_point(model, data, body, anchor)
            local = data.xmat[body].reshape(3, 3).T @ (tip - data.xpos[body])
            mj_spec.body(spec.digits[digit].tip_body).add_site(name=f"graspflow_{digit}_tip", pos=local, size=[0.002])
        self.model = _compile(spec, mj_spec)
        self.mj_spec = mj_spec  # with the tip sites: what a simulation scene attaches
        self.data = mujoco.MjData(self.model)
        self.site_ids = np.array([self.model.site(f"graspflow_{d}_tip").id for d in self.digits])

        hinges = [j for j in range(self.model.njnt) if self.model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        self.joints = tuple(self.model.joint(j).name for j in hinges)
        for joint in spec.fixed_joints:
            _named(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint, spec.name)
        self.qpos_index = np.array([self.model.jnt_qposadr[j] for j in hinges])
        self.dof_index = np.array([self.model.jnt_dofadr[j] for j in hinges])
        limited = np.array([self.model.jnt_limited[j] for j in hinges], dtype=bool)
        ranges = np.array([self.model.jnt_range[j] for j in hinges]).reshape(-1, 2)
        self.lower = np.where(limited, ranges[:, 0], -np.pi)
        self.upper = np.where(limited, ranges[:, 1], np.pi)
        # Retargeting moves the independent coordinates (one per leader joint); uncoupled hands have
        # one per hinge.
        self.coupling = coupling_of(self.model, self.joints, self.lower, self.upper, spec.couplings, spec.name)
        coordinates = self.coupling.coordinates
        for joint in spec.fixed_joints:
            if joint not in coordinates:
                raise InputError(f"map: hand {spec.name}: fixed joint {joint} follows another joint")
        z_rest = np.clip(0.0, self.coupling.lower, self.coupling.upper)
        self.rest = self.coupling.joint_values(z_rest)
        # The open hand of a grasp trial: the rest posture with the registry's ``open`` joints, clipped.
        self.open = self.rest.copy()
        for joint, value in spec.open.items():
            if joint not in self.joints:
                raise InputError(f"map: hand {spec.name}: the open hand names no joint {joint!r} of the model")
            k = self.joints.index(joint)
            self.open[k] = float(np.clip(value, self.lower[k], self.upper[k]))
        self.free = np.array([k for k, j in enumerate(coordinates) if j not in spec.fixed_joints], dtype=np.int64)
        # The cold start of tip retargeting: free coordinates mid-range, fixed ones (a wrist) at rest,
        # where the palm alignment was taken.
        z_mid = z_rest.copy()
        z_mid[self.free] = (self.coupling.lower[self.free] + self.coupling.upper[self.free]) / 2
        self.mid = self.coupling.joint_values(z_mid)

        self.data.qpos[:] = 0.0
        self.data.qpos[self.qpos_index] = self.rest
        mujoco.mj_kinematics(self.model, self.data)
        middle = self.digits.index("middle")
        base = self.data.xanchor[self.model.joint(spec.digits["middle"].base_joint).id].copy()
        self.alignment = palm_alignment(
            palm_rotation(spec.palm.distal, spec.palm.dorsal, spec.palm.side),
            base,
            self.data.site_xpos[self.site_ids[middle]],
            spec.scale,
        )
        self.actuators = tuple(self.model.actuator(a).name for a in range(self.model.nu))
        self._ctrl_matrix, self._ctrl_offset, self._moments = _ctrl_map(self.model, self.qpos_index, self.dof_index)

    @property
    def scale(self) -> float:
        return self.alignment.scale

    def chain(self, site: int) -> np.ndarray:
        """Positions (in ``joints``) of the hinges that move a site: those of its body and its ancestors."""
        bodies, body = set(), int(self.model.site_bodyid[site])
        while body > 0:
            bodies.add(body)
            body = int(self.model.body_parentid[body])
        names = {self.model.joint(j).name for j in range(self.model.njnt) if self.model.jnt_bodyid[j] in bodies}
        return np.array([k for k, joint in enumerate(self.joints) if joint in names], dtype=np.int64)

    def tips(self, q: np.ndarray) -> np.ndarray:
        """Fingertip positions (n_digits, 3), model frame, of one posture of the hinge joints."""
        self.data.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site_ids].copy()

    def ctrl(self, q: np.ndarray) -> np.ndarray:
        """Actuator controls that hold posture ``q`` in free motion: a servo's target is its joint's angle
        or its tendon's length (the Shadow hand's J1 + J2, an iCub motor's coupled phalanges); a force
        input (a soft finger's pressure) the least-squares force whose torques balance the joint springs
        at ``q``. Clipped to the control range."""
        values = self._ctrl_matrix @ np.asarray(q, dtype=float) + self._ctrl_offset
        limited = self.model.actuator_ctrllimited.astype(bool)
        low, high = self.model.actuator_ctrlrange[:, 0], self.model.actuator_ctrlrange[:, 1]
        return np.where(limited, np.clip(values, low, high), values)

    def closing_units(self, actuators: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Per actuator, the control change and the actuator-length change of one radian of closing: a
        servo's target is its length (a joint's angle, a tendon's summed angles), so both are 1; a force
        input (a soft finger's pressure) has no target length, so its unit is the pressure that bends its
        joints one radian each in free motion, and its length over its summed moment arms reads their mean
        angle."""
        rows = np.array([self.actuators.index(a) for a in actuators], dtype=int)
        ctrl_per_rad, length_per_rad = np.ones(len(rows)), np.ones(len(rows))
        force = self.model.actuator_biastype[rows] == mujoco.mjtBias.mjBIAS_NONE
        support = self._moments[rows] != 0
        ctrl_per_rad[force] = (self._ctrl_matrix[rows] * support).sum(axis=1)[force]
        length_per_rad[force] = np.abs(self._moments[rows]).sum(axis=1)[force]
        return ctrl_per_rad, length_per_rad

    def self_penetration(self, q: np.ndarray) -> float:
        """The deepest overlap (metres, >= 0) between the hand's own colliding geoms in posture ``q``."""
        self.data.qpos[self.qpos_index] = q
        mujoco.mj_fwdPosition(self.model, self.data)
        depths = [-self.data.contact[k].dist for k in range(self.data.ncon)]
        return float(max([0.0, *depths]))


def load_hand(
    name: str, *, path: Path | None = None, menagerie_root: Path | None = None, spec: HandSpec | None = None
) -> RobotHand:
    """A hand of the registry, its model read from Menagerie or a path, or built."""
    spec = spec or hand_spec(name)
    file = locate_model(spec, path=path, menagerie_root=menagerie_root)
    if file is None:
        from graspflow.robot.builders import BUILDERS

        return RobotHand(spec, BUILDERS[spec.model.builder]())
    try:
        mj_spec = mujoco.MjSpec.from_file(str(file))
    except Exception as exc:
        raise InputError(f"map: hand {spec.name}: cannot read {file}: {exc}") from None
    return RobotHand(spec, mj_spec)


def _compile(spec: HandSpec, mj_spec: mujoco.MjSpec) -> mujoco.MjModel:
    try:
        return mj_spec.compile()
    except Exception as exc:
        raise InputError(f"map: hand {spec.name}: the model does not compile: {exc}") from None


def _named(model: mujoco.MjModel, kind, name: str, hand: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        what = "body" if kind == mujoco.mjtObj.mjOBJ_BODY else "joint"
        raise InputError(f"map: hand {hand}: the model has no {what} {name!r}")
    return index


def _rest_posture(model: mujoco.MjModel) -> np.ndarray:
    """qpos with every limited joint at zero clipped into its range."""
    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_limited[j]:
            address = model.jnt_qposadr[j]
            qpos[address] = np.clip(qpos[address], *model.jnt_range[j])
    return qpos


def _farthest_point(model: mujoco.MjModel, data: mujoco.MjData, body: int, anchor: np.ndarray) -> np.ndarray:
    """The fingertip: the body's collision geometry farthest from the digit's base joint, found along
    the direction from that joint to the body's geometry."""
    geoms = collision_geoms(model, body)
    centre = np.mean([data.geom_xpos[g] for g in geoms], axis=0)
    direction = centre - anchor
    direction /= np.linalg.norm(direction)
    candidates = [support_point(model, data, g, direction) for g in geoms]
    return max(candidates, key=lambda p: float((p - anchor) @ direction))


def _ctrl_map(model: mujoco.MjModel, qpos_index: np.ndarray, dof_index: np.ndarray):
    """(n_actuators, n_hinges) matrix and offset: each control as an affine function of the hinges; and
    the actuators' moment arms on the hinges (actuator length per hinge angle)."""
    column = {int(address): k for k, address in enumerate(qpos_index)}
    n = len(qpos_index)
    moments = np.zeros((model.nu, n))  # actuator length per hinge angle (its moment arm on each hinge)
    for a in range(model.nu):
        target = model.actuator_trnid[a, 0]
        gear = model.actuator_gear[a, 0]
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
            moments[a, column[int(model.jnt_qposadr[target])]] = gear
        elif model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON:
            start, count = model.tendon_adr[target], model.tendon_num[target]
            for w in range(start, start + count):
                if model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                    raise InputError(f"actuator {model.actuator(a).name}: only fixed (joint) tendons are supported")
                moments[a, column[int(model.jnt_qposadr[model.wrap_objid[w]])]] += gear * model.wrap_prm[w]
        else:
            raise InputError(f"actuator {model.actuator(a).name}: only joint and tendon actuators are supported")
    matrix, offset = moments.copy(), np.zeros(model.nu)
    # A servo (bias -kp * length) holds its own length; a force input (no bias) must balance the springs.
    forces = np.flatnonzero(model.actuator_biastype == mujoco.mjtBias.mjBIAS_NONE)
    if len(forces):
        stiffness = np.array([model.jnt_stiffness[model.dof_jntid[d]] for d in dof_index])
        springref = np.array([model.qpos_spring[model.jnt_qposadr[model.dof_jntid[d]]] for d in dof_index])
        torque_per_ctrl = moments[forces].T * model.actuator_gainprm[forces, 0]  # (n_hinges, n_forces)
        solve = np.linalg.pinv(torque_per_ctrl)
        matrix[forces] = solve * stiffness
        offset[forces] = -solve @ (stiffness * springref)
    return matrix, offset, moments
