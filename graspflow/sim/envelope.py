"""Kinematic enveloping (the kinaesthetic paper's section II-C, Algorithm 1): the fingers close until they stall.

Every command period each enveloping actuator's target rises by ``c`` (2.5 degrees); a joint is
stationary once its encoder (the actuator's length: a joint angle, or a tendon's summed angles) moved
less than ``x_f`` (10 degrees) over the last ``t_f / T`` commands (the kinaesthetic paper: t_f = 10 s at T = 1.6 s,
so 7 commands). A force input (a soft finger's pressure) has no target angle: its step is the pressure
that bends its joints ``c`` each in free motion, and its encoder the mean angle of its joints. The grasp
succeeds when at least P = ceil(6/9 x n) of the n enveloping joints are stationary (the kinaesthetic paper: 6 of the
iCub's 9). A joint counts as stationary only while a link it moves touches the object: the paper's
stationary joints are those the object stopped, and a finger that closed on nothing, at its limit, has
not enveloped anything. A target that reaches its limit stops rising; when all have, enveloping ends.
Torques stay within each actuator's forcerange, so a stalled finger squeezes with a bounded force however
far its target runs ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class EnvelopeSettings:
    increment_deg: float = 2.5  # c
    period_s: float = 0.04  # T: one command every period (the kinaesthetic paper's 1.6 s is the real iCub's)
    horizon_commands: int = 7  # t_f / T = 10 / 1.6, rounded up
    threshold_deg: float = 10.0  # x_f
    stationary_share: float = 6 / 9  # P >= ceil(share x n): the kinaesthetic paper's 6 of 9 joints
    max_commands: int = 200


@dataclass(frozen=True)
class EnvelopeResult:
    success: bool
    stationary: int  # P when enveloping ended
    needed: int
    commands: int
    seconds: float
    ended_by: str  # "stationary", "limits" or "commands"
    stationary_actuators: tuple[int, ...]


def envelope(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    actuators: np.ndarray,
    signs: np.ndarray,
    settings: EnvelopeSettings = EnvelopeSettings(),
    ctrl_per_rad: np.ndarray | None = None,
    length_per_rad: np.ndarray | None = None,
    object_body: int | None = None,
) -> EnvelopeResult:
    """Algorithm 1 on ``actuators`` (``signs`` +1 where a rising control closes the hand) from the current
    state, which ``data`` keeps. ``ctrl_per_rad`` and ``length_per_rad`` (RobotHand.closing_units; default
    1, a position servo's) turn the increment into a control step and the actuator's length into its
    encoder angle. With ``object_body``, a joint is stationary only while a link it moves touches it."""
    actuators, signs = np.asarray(actuators, dtype=int), np.asarray(signs, dtype=float)
    ones = np.ones(len(actuators))
    ctrl_per_rad = ones if ctrl_per_rad is None else np.asarray(ctrl_per_rad, dtype=float)
    length_per_rad = ones if length_per_rad is None else np.asarray(length_per_rad, dtype=float)
    needed = max(1, math.ceil(settings.stationary_share * len(actuators) - 1e-9))
    step = np.deg2rad(settings.increment_deg) * ctrl_per_rad
    low, high = model.actuator_ctrlrange[actuators, 0], model.actuator_ctrlrange[actuators, 1]
    limited = model.actuator_ctrllimited[actuators].astype(bool)
    steps_per_command = max(1, round(settings.period_s / model.opt.timestep))
    history = [data.actuator_length[actuators] / length_per_rad]
    links = None if object_body is None else _moved_links(model, data, actuators)
    target = data.ctrl[actuators].copy()
    moving = np.ones(len(actuators), dtype=bool)
    stationary = np.zeros(len(actuators), dtype=bool)
    ended_by, command = "commands", 0
    for command in range(1, settings.max_commands + 1):  # noqa: B007 (the count is reported)
        target[moving] += signs[moving] * step[moving]
        at_limit = limited & ((target >= high) | (target <= low))
        target = np.where(limited, np.clip(target, low, high), target)
        moving &= ~at_limit
        data.ctrl[actuators] = target
        mujoco.mj_step(model, data, steps_per_command)
        history.append(data.actuator_length[actuators] / length_per_rad)
        if len(history) > settings.horizon_commands:
            moved = np.abs(history[-1] - history[-1 - settings.horizon_commands])
            stationary = moved < np.deg2rad(settings.threshold_deg)
            if links is not None:
                stationary &= _touching(model, data, links, object_body)
            if stationary.sum() >= needed:
                ended_by = "stationary"
                break
        if not moving.any():
            ended_by = "limits"
            break
    return EnvelopeResult(
        ended_by == "stationary",
        int(stationary.sum()),
        needed,
        command,
        command * steps_per_command * model.opt.timestep,
        ended_by,
        tuple(int(a) for a in actuators[stationary]),
    )


def _moved_links(model: mujoco.MjModel, data: mujoco.MjData, actuators: np.ndarray) -> np.ndarray:
    """(n_actuators, n_bodies): the bodies each actuator moves, its joints' bodies and everything they carry."""
    moments = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(moments, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    moved = np.zeros((len(actuators), model.nbody), dtype=bool)
    for row, actuator in enumerate(actuators):
        moved[row, model.dof_bodyid[np.flatnonzero(moments[actuator])]] = True
    for body in range(1, model.nbody):  # parents come before their children
        moved[:, body] |= moved[:, model.body_parentid[body]] & (model.body_parentid[body] != 0)
    return moved


def _touching(model: mujoco.MjModel, data: mujoco.MjData, links: np.ndarray, object_body: int) -> np.ndarray:
    """Per actuator, whether a body it moves is in contact with the object."""
    touched = np.zeros(model.nbody, dtype=bool)
    for k in range(data.ncon):
        first, second = model.geom_bodyid[data.contact[k].geom1], model.geom_bodyid[data.contact[k].geom2]
        if first == object_body:
            touched[second] = True
        elif second == object_body:
            touched[first] = True
    return (links & touched).any(axis=1)
