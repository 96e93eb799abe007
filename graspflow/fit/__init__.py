"""Fit: marker or keypoint recordings to joint angles (calibration, EKF/RTS/UKF, static IK)."""
