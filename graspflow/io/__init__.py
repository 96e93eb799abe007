"""Readers and writers of the recording formats, and the artifact store with its atomic commit.

Other modules that touch files: the config loader (the YAML config), the runner (its lock file), ingest
(joint-angle tables, glove calibrations and segmentation tables, read with pandas), the lab (the recordings
it writes), the report (the artifacts and figures it embeds), renders (PNGs into a stage's staging folder),
and readers of package data and models (reference postures, layouts, paper values, robot hands).
"""
