"""Pull-out tests: a force on the held object rising at a fixed rate until the object slips.

A test ends when the object has moved more than ``max_shift_m`` or turned more than ``max_turn_deg``
relative to a reference body (the palm), the limits of DexGraspBench's success criterion. Two forces are
reported: the slip force, applied when the test ended (what grades a grasp, seed 002 Table II: a
compliant grip that yields 2 cm has given way, whether its contacts slid or its fingers bent), and the
onset force, applied when the sliding that ended the test began (the last time the object's speed
relative to the palm rose above ``slip_speed_m_s``). The force keeps rising while the object slides
the 2 cm, so the slip force of a stiff grip exceeds its friction limit by the ramp's rate times that
time; the onset force is the friction limit itself. A grip that holds to the ramp's maximum gets the
maximum for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

DIRECTIONS = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}


@dataclass(frozen=True)
class PullSettings:
    rate_n_per_s: float = 20.0  # how fast the force rises
    max_force_n: float = 100.0  # the ramp's end: a grasp that holds this gets it as its slip force
    max_shift_m: float = 0.02
    max_turn_deg: float = 15.0
    slip_speed_m_s: float = 0.005  # relative speed that marks the start of sliding
    check_every: int = 5  # steps between looks at the object's pose (10 ms at a 2 ms step)


@dataclass(frozen=True)
class PullResult:
    direction: str
    slip_force_n: float  # applied when the object had moved the limit (the ramp's maximum if it never did)
    onset_force_n: float  # applied when that last slide began
    slipped: bool
    shift_m: float  # at the end of the test
    turn_deg: float
    steps: int


def _relative_pose(data: mujoco.MjData, body: int, reference: int | None) -> tuple[np.ndarray, np.ndarray]:
    position, rotation = data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()
    if reference is None:
        return position, rotation
    frame = data.xmat[reference].reshape(3, 3)
    return frame.T @ (position - data.xpos[reference]), frame.T @ rotation


def pull(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int,
    direction: str,
    reference: int | None = None,
    settings: PullSettings = PullSettings(),
) -> PullResult:
    """Ramp a force (world ``direction``) on ``body`` from the current state, which ``data`` keeps."""
    unit = np.asarray(DIRECTIONS[direction])
    start_position, start_rotation = _relative_pose(data, body, reference)
    dt = model.opt.timestep
    steps = int(np.ceil(settings.max_force_n / settings.rate_n_per_s / dt))
    every = max(1, settings.check_every)
    force, shift, turn, onset, sliding = 0.0, 0.0, 0.0, 0.0, False
    previous = start_position
    for step in range(1, steps + 1):
        force = min(settings.max_force_n, settings.rate_n_per_s * step * dt)
        data.xfrc_applied[body, :3] = force * unit
        mujoco.mj_step(model, data)
        if step % every and step != steps:
            continue
        position, rotation = _relative_pose(data, body, reference)
        speed = float(np.linalg.norm(position - previous)) / (every * dt)
        previous = position
        if speed > settings.slip_speed_m_s and not sliding:  # it began to slide within this look's interval
            onset = min(settings.max_force_n, settings.rate_n_per_s * max(0, step - every) * dt)
        sliding = speed > settings.slip_speed_m_s
        shift = float(np.linalg.norm(position - start_position))
        cosine = (np.trace(start_rotation.T @ rotation) - 1.0) / 2.0
        turn = float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
        if shift > settings.max_shift_m or turn > settings.max_turn_deg:
            data.xfrc_applied[body, :3] = 0.0
            return PullResult(direction, force, onset, True, shift, turn, step)
    data.xfrc_applied[body, :3] = 0.0
    return PullResult(direction, settings.max_force_n, settings.max_force_n, False, shift, turn, steps)
