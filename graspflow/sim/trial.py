"""One grasp trial: preshape, lift, and pull-out tests in six directions, graded (the kinaesthetic paper's III)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from graspflow.robot.hand import RobotHand
from graspflow.sim.envelope import EnvelopeResult, EnvelopeSettings, envelope
from graspflow.sim.grade import grade
from graspflow.sim.physics import command
from graspflow.sim.pull import DIRECTIONS, PullResult, PullSettings, pull, rolled_out_pulls, step_through
from graspflow.sim.quality import q1
from graspflow.sim.scene import Scene, deepest_overlap


@dataclass(frozen=True)
class TrialSettings:
    approach_m: float = 0.0  # the hand preshapes this far back from the grasp pose, then moves in
    approach_s: float = 0.5
    preshape_s: float = 0.6  # the controls move from the open hand to the preshape over this time
    close_s: float = 0.6  # with a grasp posture: the controls move from the preshape to it over this time
    settle_s: float = 0.3
    lift_m: float = 0.10
    lift_s: float = 1.0
    hold_s: float = 0.3
    lifted_min_m: float = 0.05  # the object rose at least this much with the hand: lifted
    force_scale: float = 1.0  # the grade bands' scale for this hand
    pull: PullSettings = field(default_factory=PullSettings)
    envelope: EnvelopeSettings | None = field(default_factory=EnvelopeSettings)  # None: preshape only
    # The object's friction and mass during the pulls (None: its own): the same grasp at other values.
    pull_mu: float | None = None
    pull_mass_kg: float | None = None
    # The hand's actuator force limits during the pulls, as a multiple of the model's (None: as built).
    pull_forcerange_scale: float | None = None
    rollout_pulls: bool = False  # the six pulls rolled out together by mujoco.rollout, not stepped here
    # The approach turns about its axis by the first of approach_turns_deg at which the open hand clears
    # the table; a hand still in the table is raised clear of it, and one in the object backs off along
    # the palm normal in steps of backoff_step_m; each at most backoff_max_m (the kinaesthetic paper's III-B: the hand
    # within 5 cm of the grasping point).
    approach_turns_deg: tuple[float, ...] = (0.0, 180.0)
    backoff_step_m: float = 0.005
    backoff_max_m: float = 0.05
    overlap_tolerance_m: float = 0.001


@dataclass(frozen=True)
class TrialResult:
    lifted: bool
    rise_m: float
    pulls: tuple[PullResult, ...]
    weakest_n: float
    grade: int
    contacts: int  # hand-object contacts once lifted
    penetration_m: float  # deepest hand-object overlap once lifted
    enveloping: EnvelopeResult | None
    q1: float  # Ferrari-Canny, of the hand-object contacts when the fingers have closed
    steps: int = 0  # mj_step calls: up to the lifted state, then every pull's
    turn_deg: float = 0.0  # the approach's turn about its axis
    raised_m: float = 0.0  # how far the start was raised to clear the table
    backoff_m: float = 0.0  # how far the start was backed off along the palm normal to clear the object
    start_overlap_m: float = 0.0  # the overlap left at the start
    start_in_collision: bool = False  # that overlap is beyond the settings' tolerance


def _steps(model: mujoco.MjModel, seconds: float) -> int:
    return max(1, round(seconds / model.opt.timestep))


def _ramp(start: np.ndarray, end: np.ndarray, steps: int) -> np.ndarray:
    """(steps, n): from ``start`` to ``end`` in equal parts, ``start`` itself left out."""
    return start + (end - start) * np.arange(1, steps + 1)[:, None] / steps


def hand_contacts(scene: Scene, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The contacts on the object of anything but the world (the table): points, normals into the object
    and overlap depths (>= 0 when penetrating)."""
    model = scene.model
    points, normals, depths = [], [], []
    for k in range(data.ncon):
        contact = data.contact[k]
        first, second = int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])
        if scene.object_body not in (first, second) or 0 in (first, second):
            continue
        normal = np.array(contact.frame[:3])  # from geom1 towards geom2
        points.append(np.array(contact.pos))
        normals.append(normal if second == scene.object_body else -normal)
        depths.append(-float(contact.dist))
    return np.array(points).reshape(-1, 3), np.array(normals).reshape(-1, 3), np.array(depths)


def contact_quality(scene: Scene, data: mujoco.MjData, mu: float) -> float:
    """Q1 of the hand's contacts on the object in ``data``."""
    points, normals, _ = hand_contacts(scene, data)
    frame = data.xmat[scene.object_body].reshape(3, 3)
    return q1(points, normals, mu, data.xipos[scene.object_body], frame=frame)


def _set_object_for_pulls(model: mujoco.MjModel, body: int, mu: float | None, mass_kg: float | None) -> None:
    """Give the object another sliding friction (all its geoms) or mass (inertia scaled with it)."""
    if mu is not None:
        first = model.body_geomadr[body]
        model.geom_friction[first : first + model.body_geomnum[body], 0] = mu
    if mass_kg is not None:
        model.body_inertia[body] *= mass_kg / model.body_mass[body]
        model.body_mass[body] = mass_kg


def _place_hand(scene: Scene, data: mujoco.MjData, position: np.ndarray, quaternion: np.ndarray) -> None:
    """Put the hand base and its mocap target at a pose (the weld between them holds) and update the
    kinematics."""
    address = scene.model.jnt_qposadr[scene.model.body_jntadr[scene.hand_base]]
    position, quaternion = command(position), command(quaternion)
    data.qpos[address : address + 3], data.qpos[address + 3 : address + 7] = position, quaternion
    data.mocap_pos[scene.target], data.mocap_quat[scene.target] = position, quaternion
    mujoco.mj_kinematics(scene.model, data)


def _turned(scene: Scene, turn_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """The hand base's pose turned by ``turn_deg`` about the approach axis (the palm normal through the
    object's centre), from the pose the scene was built with."""
    turn = np.empty(4)
    mujoco.mju_axisAngle2Quat(turn, scene.palm_normal, np.deg2rad(turn_deg))
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, turn)
    model = scene.model
    centre = model.body_pos[scene.object_body]
    position = centre + rotation.reshape(3, 3) @ (model.body_pos[scene.target_body] - centre)
    quaternion = np.empty(4)
    mujoco.mju_mulQuat(quaternion, turn, model.body_quat[scene.target_body])
    return command(position), command(quaternion)


def _least_overlap(options, overlap_at, tolerance: float) -> tuple[float, object]:
    """The first option whose overlap is within ``tolerance``, else the one that overlaps least (the
    earlier of equals); returns (overlap, option)."""
    best = (np.inf, None)
    for option in options:
        overlap = overlap_at(option)
        if overlap < best[0] - 1e-6:
            best = (overlap, option)
        if overlap <= tolerance:
            break
    return best


def _clear_start(scene: Scene, data: mujoco.MjData, settings: TrialSettings) -> tuple:
    """Where and how the open hand starts (``mj_geomDistance``): the first of ``approach_turns_deg`` about
    the approach axis at which it clears the table (else the one that overlaps it least), raised until it
    clears the table, then backed off along the palm normal in steps until it clears the object (at most
    ``backoff_max_m`` each). Returns the start position and orientation, the turn, how far it was raised
    and backed off, and the overlap left there; ``data`` is left at the start."""
    tolerance, table = settings.overlap_tolerance_m, scene.obstacles[1]

    def table_overlap(turn: float) -> float:
        _place_hand(scene, data, *_turned(scene, turn))
        return deepest_overlap(scene, data, table)

    in_table, turn = _least_overlap(settings.approach_turns_deg, table_overlap, tolerance)
    grasp, quaternion = _turned(scene, turn)
    raised = 0.0
    if in_table > tolerance:  # else the table pushes the hand up at the start
        raised = min(in_table + tolerance, settings.backoff_max_m)
        grasp = grasp + np.array([0.0, 0.0, raised])

    def overlap_backed_off(backoff: float) -> float:
        _place_hand(scene, data, grasp - backoff * scene.palm_normal, quaternion)
        return deepest_overlap(scene, data)

    steps = round(settings.backoff_max_m / settings.backoff_step_m)
    backoffs = [k * settings.backoff_step_m for k in range(steps + 1)]
    overlap, backoff = _least_overlap(backoffs, overlap_backed_off, tolerance)
    _place_hand(scene, data, grasp - backoff * scene.palm_normal, quaternion)
    return grasp - backoff * scene.palm_normal, quaternion, turn, raised, backoff, overlap


def run_trial(
    scene: Scene,
    hand: RobotHand | None,
    preshape: np.ndarray | None,
    settings: TrialSettings,
    after_hold: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    grasp: np.ndarray | None = None,
) -> TrialResult:
    """The trial from the hand's open posture (``RobotHand.open``), ``approach_m`` back from the grasp pose
    (the kinaesthetic paper: within 5 cm of the grasping point): the controls ramp to ``preshape``'s, the hand
    moves in, closes to ``grasp``'s controls where there is a grasp posture, envelops, rises ``lift_m``, and
    from the lifted state each direction's pull starts afresh. ``after_hold`` sees the state after the lift
    and hold, lifted or not (a snapshot)."""
    model = scene.model
    data = mujoco.MjData(model)
    open_ctrl = np.zeros(0)
    grasp_position = np.zeros(3)
    turn = raised = backoff = overlap = 0.0
    if hand is not None:
        data.qpos[scene.hand_qpos] = hand.open
        open_ctrl = command(hand.ctrl(hand.open))
        data.ctrl[scene.hand_actuators] = open_ctrl
        grasp_position, quaternion, turn, raised, backoff, overlap = _clear_start(scene, data, settings)
        _place_hand(scene, data, grasp_position - settings.approach_m * scene.palm_normal, quaternion)
    mujoco.mj_forward(model, data)
    start_z = float(data.xpos[scene.object_body][2])
    if hand is not None and preshape is not None:
        controls = _ramp(open_ctrl, command(hand.ctrl(preshape)), _steps(model, settings.preshape_s))
        step_through(model, data, data.ctrl, controls, scene.hand_actuators)
    if hand is not None:
        back = data.mocap_pos[scene.target].copy()
        step_through(
            model, data, data.mocap_pos[scene.target], _ramp(back, grasp_position, _steps(model, settings.approach_s))
        )
    mujoco.mj_step(model, data, _steps(model, settings.settle_s))
    if hand is not None and grasp is not None:
        start = data.ctrl[scene.hand_actuators].copy()
        controls = _ramp(start, command(hand.ctrl(grasp)), _steps(model, settings.close_s))
        step_through(model, data, data.ctrl, controls, scene.hand_actuators)
        mujoco.mj_step(model, data, _steps(model, settings.settle_s))
    enveloping = None
    if hand is not None and settings.envelope is not None and hand.spec.envelope:
        names = list(hand.spec.envelope)
        actuators = scene.hand_actuators[[hand.actuators.index(a) for a in names]]
        signs = np.array([hand.spec.envelope[a] for a in names], dtype=float)
        units = [command(u) for u in hand.closing_units(names)]
        enveloping = envelope(model, data, actuators, signs, settings.envelope, *units, scene.object_body)
    mu = float(model.geom_friction[model.body_geomadr[scene.object_body], 0])
    quality = contact_quality(scene, data, mu) if hand is not None else 0.0
    if hand is not None:
        path = _ramp(np.zeros(3), np.array([0.0, 0.0, settings.lift_m]), _steps(model, settings.lift_s))
        step_through(model, data, data.mocap_pos[scene.target], data.mocap_pos[scene.target] + path)
    mujoco.mj_step(model, data, _steps(model, settings.hold_s))
    if after_hold is not None:
        after_hold(model, data)
    rise = float(data.xpos[scene.object_body][2]) - start_z
    lifted = hand is not None and rise >= settings.lifted_min_m
    depths = hand_contacts(scene, data)[2] if hand is not None else np.zeros(0)
    contacts, penetration = len(depths), float(depths.max(initial=0.0))
    steps = round(data.time / model.opt.timestep)
    pulls: list[PullResult] = []
    if lifted:
        _set_object_for_pulls(model, scene.object_body, settings.pull_mu, settings.pull_mass_kg)
        if settings.pull_forcerange_scale is not None:
            model.actuator_forcerange[scene.hand_actuators] *= settings.pull_forcerange_scale
        mujoco.mj_forward(model, data)
        lifted_state = mujoco.MjData(model)
        mujoco.mj_copyData(lifted_state, model, data)
        if settings.rollout_pulls:
            pulls = rolled_out_pulls(
                model, lifted_state, scene.object_body, list(DIRECTIONS), scene.hand_base, settings.pull
            )
        else:
            for direction in DIRECTIONS:
                trial = mujoco.MjData(model)
                mujoco.mj_copyData(trial, model, lifted_state)
                pulls.append(pull(model, trial, scene.object_body, direction, scene.hand_base, settings.pull))
    weakest = min((p.slip_force_n for p in pulls), default=0.0)
    return TrialResult(
        lifted,
        rise,
        tuple(pulls),
        weakest,
        grade(lifted, weakest, settings.force_scale),
        contacts,
        penetration,
        enveloping,
        quality,
        steps + sum(p.steps for p in pulls),
        turn,
        raised,
        backoff,
        overlap,
        overlap > settings.overlap_tolerance_m,
    )
