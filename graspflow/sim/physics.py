"""Contact settings under which a pinch holds what Coulomb friction says it should.

With MuJoCo's defaults (pyramidal cones, impratio 1) a pinch of two pads pressing with N slips well below
2 mu N; elliptic cones with a high impratio (or noslip iterations) and the object's friction taking
precedence (contact priority) bring the slip force to within a few per cent of it (tests/test_sim.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

# Everything a trial hands to MuJoCo (poses, joint targets, control steps) is rounded to this many decimals
# of its SI unit (a nanometre, a nanoradian). Contact dynamics amplify a difference in the last bits of a
# command, such as another BLAS kernel or CPU leaves in the stages before or in a pose's matrix product,
# into another grasp; rounded, the same inputs give the same trial.
COMMAND_DECIMALS = 9


def command(values) -> np.ndarray:
    """``values`` rounded as MuJoCo is given them (:data:`COMMAND_DECIMALS`)."""
    return np.round(np.asarray(values, dtype=float), COMMAND_DECIMALS)


@dataclass(frozen=True)
class ContactSettings:
    timestep: float = 0.002  # s
    impratio: float = 100.0  # frictional over normal constraint impedance: stiff friction
    noslip_iterations: int = 0
    condim: int = 4  # sliding and torsional friction at an object's contacts
    torsional: float = 0.005  # m: torsional friction coefficient
    rolling: float = 0.0001  # m


def apply_settings(spec: mujoco.MjSpec, settings: ContactSettings = ContactSettings()) -> None:
    """Elliptic friction cones, the impratio, noslip iterations and the integrator on a scene being built."""
    spec.option.timestep = settings.timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = settings.impratio
    spec.option.noslip_iterations = settings.noslip_iterations
    # implicit in the velocity terms: stable with stiff servos and joint damping at a 2 ms step
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def object_contacts(geom: mujoco.MjsGeom, friction: float, settings: ContactSettings = ContactSettings()) -> None:
    """The object's friction and condim govern its contacts: it outranks every other geom (priority)."""
    geom.friction = [friction, settings.torsional, settings.rolling]
    geom.condim = settings.condim
    geom.priority = 1
