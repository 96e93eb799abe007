"""An approximation of the RBO Hand 3 (right), built with MjSpec: soft pneumatic digits as chains of
spring hinges, one pressure input per finger.

The RBO Hand 3 (Puhlmann, Harris and Brock, "RBO Hand 3: A platform for soft dexterous manipulation",
IEEE T-RO 2022) has PneuFlex fingers: an inflated chamber bends the whole finger, which conforms to an
object where it touches it. There is no public simulation model. Here each finger is ``SEGMENTS``
capsule segments on hinges of stiffness ``STIFFNESS``; its pressure input pulls a fixed tendon of moment
arm ``MOMENT_ARM`` over every segment, so that in free motion each segment settles at
``u * FULL_FORCE * MOMENT_ARM / STIFFNESS`` and the finger bends evenly, while a segment stopped by
contact leaves the others free to wrap on. The thumb has its own inputs: an opposition hinge that swings
it out of the palm plane, and a flexion input over its segments. At zero the thumb lies in the palm plane,
perpendicular to the index finger (the contactpose paper's section IV-C).

The input is the contactpose paper's normalised actuation: 0 deflated, 1 the full bend, which is a human finger at 90
degrees in each of its three joints (the angles are "normalised to 90 degrees"); 1 bends each of the four
segments 67.5 degrees, the same 270 degrees in all. Sizes are graspflow's nominal 18.5 cm human hand;
segment count, stiffness and moment arm are this approximation's choices, not the hand's measurements.
"""

from __future__ import annotations

import mujoco
import numpy as np

from graspflow.hand.model import HandGeometry
from graspflow.robot.builders.parts import (
    FLEX,
    THUMB_BASE_QUAT,
    THUMB_FLEX,
    THUMB_OPPOSE,
    JointSpec,
    add_fixed_tendon,
    add_palm,
    add_segment,
    exclude_pairs,
    finger_bases,
    new_spec,
)

HAND_LENGTH_M = 0.185
SEGMENTS = 4  # per finger; the thumb has three
FINGER_RADIUS_M = 0.007
STIFFNESS = 0.05  # N m / rad per segment
DAMPING = 0.004  # N m s / rad: settles a free segment within about 0.5 s
MOMENT_ARM = 0.01  # m: the tendon's lever on every segment
FULL_BEND_DEG = 67.5  # a segment's bend at full pressure: 4 x 67.5 = 3 x 90 degrees
OPPOSITION_DEG = 90.0
OPPOSITION_STIFFNESS = 0.1
FINGERS = ("index", "middle", "ring", "little")


def full_force(stiffness: float, bend_deg: float) -> float:
    """The tendon force (N) of input 1: the one that bends a free segment ``bend_deg``."""
    return np.deg2rad(bend_deg) * stiffness / MOMENT_ARM


def segment_joints(digit: str, count: int) -> list[str]:
    return [f"{digit}_s{k}" for k in range(1, count + 1)]


def _pressure_input(spec: mujoco.MjSpec, name: str, joints: list[str], force: float) -> None:
    add_fixed_tendon(spec, name, dict.fromkeys(joints, MOMENT_ARM))
    actuator = spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=name)
    actuator.set_to_motor()
    actuator.gainprm[0] = force  # tendon force per unit of normalised pressure
    actuator.ctrlrange = [0.0, 1.0]
    actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def build_rbo3() -> mujoco.MjSpec:
    L = HAND_LENGTH_M
    geometry = HandGeometry.nominal(L)
    spec = new_spec("graspflow_rbo_hand_3_approximation")
    palm = add_palm(spec, (0.2 * L, 0.16 * L, 0.012), (0.2 * L, -0.035 * L, 0.0))
    bases = finger_bases(geometry)
    bend = JointSpec("", FLEX, (0.0, FULL_BEND_DEG), STIFFNESS, DAMPING)
    for finger, base in bases.items():
        length = sum(geometry.lengths[f"{finger}_{p}"] for p in ("proximal", "middle", "distal")) / SEGMENTS
        parent, position = palm, base
        names = segment_joints(finger, SEGMENTS)
        for joint in names:
            parent = add_segment(parent, joint, position, length, FINGER_RADIUS_M, [_named(bend, joint)])
            position = (length, 0.0, 0.0)
        # a curled soft finger does not collide with itself in this approximation
        exclude_pairs(spec, ["palm", *names])
        _pressure_input(spec, finger, names, full_force(STIFFNESS, FULL_BEND_DEG))
    opposition = JointSpec("thumb_opposition", THUMB_OPPOSE, (0.0, OPPOSITION_DEG), OPPOSITION_STIFFNESS, DAMPING)
    parent = add_segment(palm, "thumb_base", geometry.cmc["thumb"], 0.0, 0.0, [opposition], quat=THUMB_BASE_QUAT)
    thumb = segment_joints("thumb", 3)
    thumb_bend = JointSpec("", THUMB_FLEX, (0.0, FULL_BEND_DEG), STIFFNESS, DAMPING)
    position = np.zeros(3)
    for joint, segment in zip(thumb, ("metacarpal", "proximal", "distal"), strict=True):
        length = geometry.lengths[f"thumb_{segment}"]
        parent = add_segment(parent, joint, position, length, FINGER_RADIUS_M, [_named(thumb_bend, joint)])
        position = (length, 0.0, 0.0)
    exclude_pairs(spec, ["palm", "thumb_base", *thumb])
    _pressure_input(spec, "thumb_opposition", ["thumb_opposition"], full_force(OPPOSITION_STIFFNESS, OPPOSITION_DEG))
    _pressure_input(spec, "thumb", thumb, full_force(STIFFNESS, FULL_BEND_DEG))
    return spec


def _named(joint: JointSpec, name: str) -> JointSpec:
    return JointSpec(name, joint.axis, joint.range_deg, joint.stiffness, joint.damping, joint.armature)
