"""The map stage: human postures, synergies and grasp types onto robot hands."""
