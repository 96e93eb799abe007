"""Data-driven grasp taxonomy: Multiple Eigenspaces (seed 000, section 3) and its naming."""
