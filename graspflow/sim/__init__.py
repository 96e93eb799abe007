"""Grasp trials in MuJoCo: scenes, kinematic enveloping, pull-out tests and grades (the kinaesthetic paper)."""
