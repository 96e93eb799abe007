"""The virtual grasping lab: recordings in real file formats, with ground truth, for every paper's experiment.

Nothing here is real data. What is simulated, with which parameters and sources, is in docs/lab.md.
"""
