"""Dataset 2: ContactPose-like static grasps (the contactpose paper), written in the real annotations.json schema."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26
from graspflow.lab.anatomy import forward_kinematics, keypoints_openpose21, rotation_matrices, sample_hand
from graspflow.lab.config import ContactPoseLab
from graspflow.lab.grasp_types import grasp_type

# ContactPose's objects (names as in its release) with the grasp the lab uses for them, and whether
# "use" needs both hands. Handoff grasps are one-handed.
CONTACTPOSE_OBJECTS: tuple[tuple[str, str, bool], ...] = (
    ("apple", "sphere", False),
    ("banana", "medium_wrap", False),
    ("binoculars", "large_diameter", True),
    ("bowl", "thumb_4_finger", False),
    ("camera", "thumb_4_finger", True),
    ("cell_phone", "thumb_4_finger", False),
    ("cup", "large_diameter", False),
    ("door_knob", "sphere", False),
    ("eyeglasses", "tripod", False),
    ("flashlight", "adducted_thumb", False),
    ("hammer", "medium_wrap", False),
    ("headphones", "thumb_4_finger", True),
    ("knife", "light_tool", False),
    ("light_bulb", "sphere", False),
    ("mouse", "sphere", False),
    ("mug", "medium_wrap", False),
    ("pan", "medium_wrap", False),
    ("ps_controller", "thumb_2_finger", True),
    ("scissors", "thumb_2_finger", False),
    ("stapler", "large_diameter", False),
    ("toothbrush", "light_tool", False),
    ("toothpaste", "tripod", False),
    ("utah_teapot", "medium_wrap", False),
    ("water_bottle", "large_diameter", False),
    ("wine_glass", "tripod", False),
)
INTENTS = ("use", "handoff")


@dataclass(frozen=True)
class ContactPoseGraspSample:
    participant: int
    object: str
    intent: str
    hands: list[dict]  # left, right: valid, joints (21, 3), moving
    with_moving: bool


def _keypoints(hand, posture: np.ndarray, rng: np.random.Generator, noise_m: float, mirror: bool) -> np.ndarray:
    k = keypoints_openpose21(hand, forward_kinematics(hand, posture[None], np.eye(4)[None]))[0]
    if mirror:  # a left hand is the mirror image of a right hand
        k = k * np.array([1.0, -1.0, 1.0])
    axis = rng.normal(size=3)
    rotation = rotation_matrices(axis / np.linalg.norm(axis), np.array(rng.uniform(0, np.pi)))
    k = k @ rotation.T + rng.uniform(-0.3, 0.3, 3) + np.array([0.0, 0.0, 0.6])
    return k + rng.normal(0.0, noise_m, k.shape)


def simulate_contactpose(
    cfg: ContactPoseLab, rng: np.random.Generator
) -> tuple[list[ContactPoseGraspSample], pd.DataFrame]:
    """All grasps (about ``missing_fraction`` of participant x object x intent left out) and their truth."""
    lower, upper = human_limits(GABICCINI26)
    thumb_rot = GABICCINI26.index("thumb_cmc_rot")
    objects = CONTACTPOSE_OBJECTS[: cfg.objects]
    grasps, truth = [], []
    n_old = 0 if cfg.old_schema_fraction == 0 else max(1, round(cfg.old_schema_fraction * cfg.participants))
    old_schema_participants = set(rng.choice(np.arange(1, cfg.participants + 1), n_old, replace=False).tolist())
    for participant in range(1, cfg.participants + 1):
        hand = sample_hand(f"p{participant}", rng)
        offset = np.deg2rad(rng.normal(0.0, 3.0, len(GABICCINI26)))
        rotation = np.deg2rad(rng.normal(35.0, 5.0))  # thumb CMC rotation: fixed per participant
        old_schema = participant in old_schema_participants
        for obj, kind_name, bimanual in objects:
            kind = grasp_type(kind_name)
            for intent in INTENTS:
                if rng.random() < cfg.missing_fraction:
                    continue
                sides = ("left", "right") if (bimanual and intent == "use") else ("right",)
                hands = []
                for side in ("left", "right"):
                    if side not in sides:
                        hands.append({"valid": False, "joints": None, "moving": False})
                        continue
                    coords = np.r_[rng.uniform(-1.0, 1.0, kind.dimension)]
                    posture = kind.posture(coords)[0] + offset + np.deg2rad(rng.normal(0.0, 2.0, 26))
                    posture[:2] = 0.0  # ContactPose keypoints carry no forearm: no wrist angles
                    posture[thumb_rot] = rotation
                    posture = np.clip(posture, lower, upper)
                    joints = _keypoints(hand, posture, rng, cfg.keypoint_noise_mm / 1000.0, side == "left")
                    hands.append({"valid": True, "joints": joints, "moving": side == "right" and intent == "use"})
                    row = {
                        "participant": participant,
                        "object": obj,
                        "intent": intent,
                        "hand": side,
                        "grasp_type": kind_name,
                        "hand_length_m": hand.hand_length_m,
                    }
                    row.update({j: posture[GABICCINI26.index(j)] for j in CONTACTPOSE23})
                    row["thumb_cmc_rot"] = rotation
                    truth.append(row)
                grasps.append(ContactPoseGraspSample(participant, obj, intent, hands, not old_schema))
    return grasps, pd.DataFrame(truth)
