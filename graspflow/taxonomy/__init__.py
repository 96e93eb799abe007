"""Data-driven grasp taxonomy: Multiple Eigenspaces (the eigenspaces paper, section 3) and its naming."""
