"""Hand models: joint names, keypoint layouts and (later) kinematics."""
