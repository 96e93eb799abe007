"""The iCub hand (right), built with MjSpec: 19 hinges driven by 9 motors through couplings.

The kinaesthetic paper's section II-A and the iCub Grasp Dataset's README: joints 7-15 of the arm are the hand's motors
(finger spread, thumb opposition, thumb proximal, thumb distal, index proximal, index distal, middle
proximal, middle distal, and ring + little together). Each distal motor drives the middle and distal
phalanges of its digit, the last one all six joints of the ring and little fingers. Here a coupled pair
is a joint equality constraint and the motor is a position servo on a fixed tendon over the joints it
drives, so that a control value is the motor's encoder angle (the sum of its joints).

Sizes: the iCub hand is about 137 mm long and 50 mm wide (Schmitz et al., "Design, realization and
sensorization of the dexterous iCub hand", Humanoids 2010); the placement of the digits and the phalanx
lengths are graspflow's nominal human proportions (:class:`graspflow.hand.model.HandGeometry`) at that
length. Encoder ranges are those of the iCub's firmware limits used by the virtual lab
(:data:`graspflow.lab.icub.ICUB_RANGE_DEG`). How the spread motor divides among index, ring and little
(1/3 radial, 1/3 and 2/3 ulnar) and the servo gains are this model's choices, not published figures.
"""

from __future__ import annotations

import mujoco
import numpy as np

from graspflow.hand.model import HandGeometry
from graspflow.robot.builders.parts import (
    ABDUCT,
    FLEX,
    THUMB_BASE_QUAT,
    THUMB_FLEX,
    THUMB_OPPOSE,
    JointSpec,
    add_fixed_tendon,
    add_palm,
    add_segment,
    couple,
    exclude_pairs,
    finger_bases,
    new_spec,
)

HAND_LENGTH_M = 0.137
FINGER_RADIUS_M = 0.0052  # the ring and little fingers, 11 mm apart, stay clear of each other
THUMB_RADIUS_M = 0.006
SERVO_KP = 0.3  # N m per rad of encoder error
SERVO_FORCE = 0.3  # N m: a child-sized hand's weak grip
# The motors in encoder order (joints 7-15), their encoder ranges (degrees) and what each drives:
# {joint: coefficient} of the tendon whose length is the encoder value.
MOTORS: tuple[tuple[str, tuple[float, float], dict[str, float]], ...] = (
    ("hand_finger", (0.0, 60.0), {"index_abd": 3.0}),
    ("thumb_oppose", (10.0, 90.0), {"thumb_oppose": 1.0}),
    ("thumb_proximal", (0.0, 90.0), {"thumb_proximal": 1.0}),
    ("thumb_distal", (0.0, 180.0), {"thumb_middle": 1.0, "thumb_distal": 1.0}),
    ("index_proximal", (0.0, 90.0), {"index_proximal": 1.0}),
    ("index_distal", (0.0, 180.0), {"index_middle": 1.0, "index_distal": 1.0}),
    ("middle_proximal", (0.0, 90.0), {"middle_proximal": 1.0}),
    ("middle_distal", (0.0, 180.0), {"middle_middle": 1.0, "middle_distal": 1.0}),
    ("pinky", (0.0, 250.0), {"ring_proximal": 1.0, "ring_middle": 1.0, "ring_distal": 1.0}),
)
# follower -> (leader, ratio): the joints a motor moves besides its tendon's.
COUPLINGS: dict[str, tuple[str, float]] = {
    "ring_abd": ("index_abd", -1.0),
    "little_abd": ("index_abd", -2.0),
    "thumb_distal": ("thumb_middle", 1.0),
    "index_distal": ("index_middle", 1.0),
    "middle_distal": ("middle_middle", 1.0),
    "ring_middle": ("ring_proximal", 1.0),
    "ring_distal": ("ring_proximal", 1.0),
    "little_proximal": ("ring_proximal", 1.0),
    "little_middle": ("ring_proximal", 1.0),
    "little_distal": ("ring_proximal", 1.0),
}
PINKY_JOINT_DEG = 250.0 / 3  # each of a finger's three joints at the pinky motor's full range


def build_icub() -> mujoco.MjSpec:
    L = HAND_LENGTH_M
    geometry = HandGeometry.nominal(L)
    spec = new_spec("graspflow_icub_right_hand")
    # The palm box ends short of the knuckles; the proximal segments' contacts with it are excluded.
    palm = add_palm(spec, (0.2 * L, 25e-3, 0.011), (0.2 * L, -0.035 * L, 0.0))
    bases = finger_bases(geometry)
    spread = {"index": (0.0, 20.0), "ring": (-20.0, 0.0), "little": (-40.0, 0.0)}
    flex_range = {"ring": (0.0, PINKY_JOINT_DEG), "little": (0.0, PINKY_JOINT_DEG)}
    digit_bodies: dict[str, list[str]] = {}
    for finger, base in bases.items():
        top = flex_range.get(finger, (0.0, 90.0))
        parent, bodies = palm, []
        if finger in spread:
            parent = add_segment(
                palm, f"{finger}_base", base, 0.0, 0.0, [JointSpec(f"{finger}_abd", ABDUCT, spread[finger])]
            )
            base, bodies = np.zeros(3), [f"{finger}_base"]
        position = base
        for phalanx in ("proximal", "middle", "distal"):
            length = geometry.lengths[f"{finger}_{phalanx}"]
            parent = add_segment(
                parent,
                f"{finger}_{phalanx}",
                position,
                length,
                FINGER_RADIUS_M,
                [JointSpec(f"{finger}_{phalanx}", FLEX, top)],
            )
            bodies.append(f"{finger}_{phalanx}")
            position = (length, 0.0, 0.0)
        digit_bodies[finger] = bodies
    thumb_base = add_segment(
        palm,
        "thumb_base",
        geometry.cmc["thumb"],
        0.0,
        0.0,
        [JointSpec("thumb_oppose", THUMB_OPPOSE, (10.0, 90.0))],
        quat=THUMB_BASE_QUAT,
    )
    parent, position, thumb = thumb_base, np.zeros(3), ["thumb_base"]
    for joint, segment in (("thumb_proximal", "metacarpal"), ("thumb_middle", "proximal"), ("thumb_distal", "distal")):
        length = geometry.lengths[f"thumb_{segment}"]
        parent = add_segment(
            parent, joint, position, length, THUMB_RADIUS_M, [JointSpec(joint, THUMB_FLEX, (0.0, 90.0))]
        )
        thumb.append(joint)
        position = (length, 0.0, 0.0)
    digit_bodies["thumb"] = thumb
    for bodies in digit_bodies.values():
        exclude_pairs(spec, ["palm", bodies[0], bodies[1]] if len(bodies) > 3 else ["palm", bodies[0]])
    # Constraints settle within about two steps, so that coupled joints follow their leader closely.
    solref = (2 * spec.option.timestep, 1.0)
    for follower, (leader, ratio) in COUPLINGS.items():
        couple(spec, follower, leader, ratio, solref)
    for motor, (low, high), terms in MOTORS:
        add_fixed_tendon(spec, motor, terms)
        actuator = spec.add_actuator(name=motor, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=motor)
        actuator.set_to_position(kp=SERVO_KP)
        actuator.ctrlrange = list(np.deg2rad([low, high]))
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-SERVO_FORCE, SERVO_FORCE]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return spec
