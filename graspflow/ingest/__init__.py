"""Ingest: recordings in real formats to validated markers, keypoints, joint_angles, tactile and trials tables."""
