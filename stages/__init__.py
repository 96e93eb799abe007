"""Thin command-line stages: parse options, load the config, read artifacts, call graspflow, write artifacts."""
