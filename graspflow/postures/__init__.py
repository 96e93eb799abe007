"""Posture selection shared by the stages that analyse postures (decompose, taxonomy, map)."""

from graspflow.postures.movements import movement_postures, movement_window

__all__ = ["movement_postures", "movement_window"]
