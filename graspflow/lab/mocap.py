"""Dataset 1: imagined grasps recorded with markers at 480 Hz, one 12 s interval per object (the eigenspaces paper)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import GABICCINI26
from graspflow.lab.anatomy import LabHand, forward_kinematics, rotation_matrices, sample_hand
from graspflow.lab.config import MocapLab
from graspflow.lab.grasp_types import OBJECTS, PRESHAPE_OPENING, REST, LabObject, family_coordinates, grasp_type
from graspflow.lab.movement import PHASE_NAMES, GraspTimeline, blend
from graspflow.lab.skin import SkinParameters, lab_marker_layout, marker_positions, occlusion_mask, sample_skin

REFERENCE_LABEL = "reference_flat"  # trials-table label of the flat-hand reference posture
_FLEXION = [k for k, j in enumerate(GABICCINI26) if j.endswith(("mcp_flex", "pip_flex")) and not j.startswith("thumb")]


@dataclass(frozen=True)
class Subject:
    name: str
    hand: LabHand
    skin: SkinParameters
    posture_offset: np.ndarray  # (26,) radians


@dataclass(frozen=True)
class MocapSession:
    """One subject-session: what the C3D file holds, and the truth behind it."""

    subject: str
    session: int
    marker_names: tuple[str, ...]
    positions_m: np.ndarray  # (n, 27, 3), NaN where occluded, with noise and soft-tissue artifact
    rate_hz: float
    trials: pd.DataFrame  # start_s, end_s, object, label: the trials table users would have
    truth: pd.DataFrame  # per frame: trial, frame, time_s, phase, grasp_type, c1, c2, 26 joints, forearm pose


def select_objects(count: int) -> tuple[LabObject, ...]:
    """``count`` objects spread over the grasp types (all 57 by default), in a fixed order."""
    if count >= len(OBJECTS):
        return OBJECTS
    by_type: dict[str, list[LabObject]] = {}
    for obj in OBJECTS:
        by_type.setdefault(obj.grasp_type, []).append(obj)
    chosen: list[LabObject] = []
    while len(chosen) < count:
        for items in by_type.values():
            if items and len(chosen) < count:
                chosen.append(items.pop(0))
    return tuple(chosen)


def sample_subject(name: str, cfg: MocapLab, rng: np.random.Generator) -> Subject:
    hand = sample_hand(name, rng, hand_length_range_m=cfg.hand_length_m, axis_tilt_deg=cfg.axis_tilt_deg)
    skin = sample_skin(lab_marker_layout(hand), rng, sta_mm=cfg.soft_tissue_mm)
    offset = np.deg2rad(rng.normal(0.0, cfg.subject_offset_deg, len(GABICCINI26)))
    return Subject(name, hand, skin, offset)


def _forearm_poses(
    t: np.ndarray, timeline: GraspTimeline, reach_m: np.ndarray, pronation: float, sway_phase: np.ndarray
) -> np.ndarray:
    """Forearm frames: it moves forward and turns while the hand preshapes, back on release, and sways."""
    out = np.broadcast_to(np.eye(4), (len(t), 4, 4)).copy()
    go = blend(t, timeline.preshape_start, timeline.hold_start) - blend(t, timeline.release_start, timeline.rest_start)
    sway = 0.001 * np.stack(
        [
            np.sin(2 * np.pi * 0.31 * t + sway_phase[0]),
            np.sin(2 * np.pi * 0.23 * t + sway_phase[1]),
            np.sin(2 * np.pi * 0.17 * t + sway_phase[2]),
        ],
        axis=1,
    )
    out[:, :3, 3] = np.array([0.0, 0.0, 0.10]) + go[:, None] * reach_m + sway
    out[:, :3, :3] = rotation_matrices(np.array([1.0, 0.0, 0.0]), go * pronation)
    return out


def simulate_session(
    subject: Subject, session: int, objects: tuple[LabObject, ...], cfg: MocapLab, rng: np.random.Generator
) -> MocapSession:
    markers = lab_marker_layout(subject.hand)
    lower, upper = human_limits(GABICCINI26)
    session_offset = np.deg2rad(rng.normal(0.0, 1.0, len(GABICCINI26)))
    rest = np.clip(REST + 0.5 * subject.posture_offset + session_offset, lower, upper)
    n_per = round(cfg.interval_s * cfg.rate_hz)
    t_local = np.arange(n_per) / cfg.rate_hz
    order = rng.permutation(len(objects))  # a random order of pictures, as in the protocol
    positions, truths, trials = [], [], []
    # A reference posture first: the hand flat on the table, fingers together, thumb alongside in the
    # palm plane (the model's zero posture, docs/hand_conventions.md), held with about 1 deg per joint.
    n_ref = round(cfg.reference_s * cfg.rate_hz)
    if n_ref:
        t_ref = np.arange(n_ref) / cfg.rate_hz
        flat = np.clip(np.deg2rad(rng.normal(0.0, 1.0, len(GABICCINI26))), lower, upper)
        angles = np.clip(flat + np.deg2rad(0.1) * np.sin(2 * np.pi * 9.0 * t_ref[:, None]), lower, upper)
        forearm = np.broadcast_to(np.eye(4), (n_ref, 4, 4)).copy()
        forearm[:, 2, 3] = 0.10
        world = forward_kinematics(subject.hand, angles, forearm)
        positions.append(marker_positions(subject.hand, markers, subject.skin, world, angles))
        truth = {
            "trial": np.ones(n_ref, dtype=np.int64),
            "frame": np.arange(n_ref, dtype=np.int64),
            "time_s": t_ref,
            "phase": np.full(n_ref, "reference", dtype=object),
            "grasp_type": np.full(n_ref, "none", dtype=object),
            "c1": np.full(n_ref, np.nan),
            "c2": np.full(n_ref, np.nan),
        }
        truth.update({joint: angles[:, j] for j, joint in enumerate(GABICCINI26)})
        truth.update(
            {
                "forearm_x": forearm[:, 0, 3],
                "forearm_y": forearm[:, 1, 3],
                "forearm_z": forearm[:, 2, 3],
                "forearm_pronation": np.zeros(n_ref),
            }
        )
        truths.append(pd.DataFrame(truth))
        trials.append({"start_s": 0.0, "end_s": cfg.reference_s, "object": "none", "label": REFERENCE_LABEL})
    first_trial = 2 if n_ref else 1
    for k, obj_index in enumerate(order):
        obj = objects[obj_index]
        kind = grasp_type(obj.grasp_type)
        coords = family_coordinates(obj, rng)
        noise = np.deg2rad(rng.normal(0.0, cfg.trial_noise_deg, len(GABICCINI26)))
        offset = subject.posture_offset + session_offset + noise
        entry, final = kind.entry_and_final(coords, offset)
        timeline = GraspTimeline.sample(rng, cfg.picture_s, cfg.interval_s)
        angles = timeline.trajectory(t_local, rest, entry, final)
        tremor = np.deg2rad(0.15) * np.sin(
            2 * np.pi * rng.uniform(8, 12) * t_local[:, None] + rng.uniform(0, 2 * np.pi, len(GABICCINI26))
        )
        angles = np.clip(angles + tremor, lower, upper)
        reach = np.array([rng.uniform(0.03, 0.06), rng.uniform(-0.01, 0.01), rng.uniform(-0.03, -0.01)])
        pronation = np.deg2rad(rng.normal(-15.0 if kind.kind == "precision" else 5.0, 5.0))
        forearm = _forearm_poses(t_local, timeline, reach, pronation, rng.uniform(0, 2 * np.pi, 3))
        world = forward_kinematics(subject.hand, angles, forearm)
        positions.append(marker_positions(subject.hand, markers, subject.skin, world, angles))
        phase = timeline.phases(t_local)
        closing = blend(t_local, timeline.closure_start, timeline.hold_start)
        c1 = np.where(phase >= 2, coords[0], np.nan)
        c1 = np.where(phase == 2, coords[0] + PRESHAPE_OPENING * (1 - closing), c1)
        truth = {
            "trial": np.full(n_per, k + first_trial, dtype=np.int64),
            "frame": np.arange(n_per, dtype=np.int64),
            "time_s": cfg.reference_s + k * cfg.interval_s + t_local,
            "phase": np.array(PHASE_NAMES, dtype=object)[phase],
            "grasp_type": np.full(n_per, obj.grasp_type, dtype=object),
            "c1": c1,
            "c2": np.where(phase >= 2, coords[1] if len(coords) > 1 else np.nan, np.nan),
        }
        truth.update({joint: angles[:, j] for j, joint in enumerate(GABICCINI26)})
        for i, axis in enumerate("xyz"):
            truth[f"forearm_{axis}"] = forearm[:, i, 3]
        truth["forearm_pronation"] = np.arctan2(forearm[:, 2, 1], forearm[:, 1, 1])
        truths.append(pd.DataFrame(truth))
        trials.append(
            {
                "start_s": cfg.reference_s + k * cfg.interval_s,
                "end_s": cfg.reference_s + (k + 1) * cfg.interval_s,
                "object": obj.name,
                "label": obj.grasp_type,
            }
        )
    xyz = np.concatenate(positions)
    xyz = xyz + rng.normal(0.0, cfg.noise_mm / 1000.0, xyz.shape)
    flexion = np.concatenate([t[[GABICCINI26[k] for k in _FLEXION]].to_numpy().mean(axis=1) for t in truths])
    closure = (flexion - flexion.min()) / max(np.ptp(flexion), 1e-9)
    hidden = occlusion_mask(
        markers, closure, rng, fraction=cfg.occlusion_fraction, mean_gap_frames=cfg.mean_gap_s * cfg.rate_hz
    )
    xyz[hidden] = np.nan
    truth = pd.concat(truths, ignore_index=True)
    truth.insert(0, "session", np.int64(session))
    truth.insert(0, "subject", subject.name)
    return MocapSession(
        subject.name, session, tuple(m.name for m in markers), xyz, cfg.rate_hz, pd.DataFrame(trials), truth
    )
