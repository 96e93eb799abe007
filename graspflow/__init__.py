"""graspflow: recordings of grasping to synergies, taxonomies, robot grasps and simulated grasp quality.

The library is pure computation. Files are touched only by :mod:`graspflow.io`; the command-line
stages live in the separate ``stages`` package, which this package never imports.
"""

__version__ = "0.1.0"
