"""Posture selection shared by the stages that analyse postures (decompose, taxonomy, map)."""

from graspflow.postures.joints import ChosenJoints, JointChoice, choose_joints, recorded_joints, restrict_to_sources
from graspflow.postures.movements import MovementPostures, movement_postures, movement_window

__all__ = [
    "ChosenJoints",
    "JointChoice",
    "MovementPostures",
    "choose_joints",
    "movement_postures",
    "movement_window",
    "recorded_joints",
    "restrict_to_sources",
]
