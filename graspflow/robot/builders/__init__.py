"""MuJoCo models that graspflow builds itself, for hands without a public actuated model."""

from __future__ import annotations

from collections.abc import Callable

import mujoco

from graspflow.robot.builders.icub import build_icub
from graspflow.robot.builders.rbo3 import build_rbo3

BUILDERS: dict[str, Callable[[], mujoco.MjSpec]] = {"icub": build_icub, "rbo3": build_rbo3}
