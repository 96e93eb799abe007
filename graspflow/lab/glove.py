"""Data set: grasps recorded with an 18-sensor data glove (a CyberGlove-II-like layout), as raw counts.

The glove has no DIP sensors and no thumb-rotation sensor. Its abduction sensors sit between neighbouring
fingers, so they measure relative abductions; the middle finger is the reference, and the glove's
``index_mcp_abd``, ``ring_mcp_abd`` and ``little_mcp_abd`` are abductions relative to the middle finger.
One palm-arch sensor bends with the little finger's CMC joint, and two wrist sensors measure flexion and
deviation. Each sensor reports an 8-bit count, linear in its joint angle with a gain and an offset that
depend on how the glove sits on the subject's hand; the thumb-abduction sensor also bends with the thumb's
CMC flexion (cross-coupling). A calibration procedure estimates each subject's gains, offsets and the
coupling with small errors: those estimates are the calibration table a glove's software exports.

Grasp postures come from the lab's grasp families (the eigenspaces paper's types), varied by object size (the family's
first coordinate), by each object's shape (a fixed offset per object, the same for every subject: a mug's
handle is held as that handle requires) and by each subject's own strategy for each type: a fixed offset per
subject and type, and a part of the way towards the type's nearest other type (a subject's tripod partly a
thumb-2-finger grasp), plus per-grasp noise, so that neighbouring types overlap as they do in real glove
recordings. Sensors drop out now and
then (NaN samples, mostly a few frames long).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.hand.joint_sets import human_limits
from graspflow.hand.joints import GABICCINI26
from graspflow.lab.config import GloveLab
from graspflow.lab.grasp_types import REST, LabObject, family_coordinates, grasp_type
from graspflow.lab.movement import GraspTimeline

# (sensor, the joint it bends with): the 18 sensors in the order the glove streams them.
SENSORS: tuple[tuple[str, str], ...] = (
    ("thumb_roll", "thumb_cmc_flex"),
    ("thumb_mcp", "thumb_mcp_flex"),
    ("thumb_ip", "thumb_ip_flex"),
    ("thumb_abduction", "thumb_cmc_abd"),
    ("index_mcp", "index_mcp_flex"),
    ("index_pip", "index_pip_flex"),
    ("middle_mcp", "middle_mcp_flex"),
    ("middle_pip", "middle_pip_flex"),
    ("ring_mcp", "ring_mcp_flex"),
    ("ring_pip", "ring_pip_flex"),
    ("little_mcp", "little_mcp_flex"),
    ("little_pip", "little_pip_flex"),
    ("index_middle_abduction", "index_mcp_abd"),
    ("middle_ring_abduction", "ring_mcp_abd"),
    ("ring_little_abduction", "little_mcp_abd"),
    ("palm_arch", "little_cmc_flex"),
    ("wrist_pitch", "wrist_flex"),
    ("wrist_yaw", "wrist_dev"),
)
SENSOR_NAMES = tuple(s for s, _ in SENSORS)
GLOVE_JOINTS = tuple(j for _, j in SENSORS)
NOMINAL_GAIN_DEG_PER_COUNT = 0.6  # 8 bits over about 150 degrees
NOMINAL_OFFSET_COUNTS = 60.0
_INDEX = {name: k for k, name in enumerate(GABICCINI26)}


@dataclass(frozen=True)
class GloveSubject:
    name: str
    gain: np.ndarray  # (18,) deg per count of each sensor on this hand
    offset: np.ndarray  # (18,) counts at zero angle
    coupling: float  # thumb-abduction counts per degree of thumb CMC flexion, in units of its own gain
    strategy: dict[str, np.ndarray]  # grasp type -> (26,) radians: this subject's way of doing it


@dataclass(frozen=True)
class GloveSession:
    subject: str
    counts: np.ndarray  # (n, 18) float, NaN where a sensor dropped out
    time_s: np.ndarray
    trials: pd.DataFrame  # start_s, end_s, object, label
    truth: pd.DataFrame  # per frame: trial, frame, time_s, grasp_type, the 18 glove joints (radians)


def glove_angles(angles: np.ndarray) -> np.ndarray:
    """The 18 angles (n, 18) a perfect glove reports for full-hand angles (n, 26): abductions relative to
    the middle finger, every other joint as it is."""
    out = angles[:, [_INDEX[j] for j in GLOVE_JOINTS]].copy()
    middle = angles[:, _INDEX["middle_mcp_abd"]]
    for k, joint in enumerate(GLOVE_JOINTS):
        if joint.endswith("_mcp_abd") and not joint.startswith("thumb"):
            out[:, k] -= middle
    return out


def sample_glove_subject(name: str, cfg: GloveLab, rng: np.random.Generator) -> GloveSubject:
    from graspflow.lab.grasp_types import grasp_types

    gain = NOMINAL_GAIN_DEG_PER_COUNT * (1.0 + rng.normal(0.0, cfg.gain_sd, len(SENSORS)))
    offset = NOMINAL_OFFSET_COUNTS + rng.normal(0.0, cfg.offset_sd_counts, len(SENSORS))
    types = grasp_types()
    bases = np.stack([t.base for t in types])
    strategy = {}
    for k, kind in enumerate(types):
        distance = np.linalg.norm(bases - kind.base, axis=1)
        distance[k] = np.inf
        towards = rng.uniform(0.0, cfg.blend) * (bases[int(np.argmin(distance))] - kind.base)
        strategy[kind.name] = towards + np.deg2rad(rng.normal(0.0, cfg.strategy_deg, len(GABICCINI26)))
    return GloveSubject(name, gain, offset, float(rng.normal(cfg.coupling, 0.05)), strategy)


def sensor_counts(subject: GloveSubject, joints_deg: np.ndarray) -> np.ndarray:
    """8-bit counts (n, 18) of the glove's joint angles (n, 18) in degrees, on this subject's hand.

    Relative abduction sensors measure the difference of neighbours: index-middle is the glove's index
    abduction, middle-ring minus its ring abduction, ring-little the ring's minus the little's."""
    column = {j: k for k, j in enumerate(GLOVE_JOINTS)}
    measured = joints_deg.copy()
    measured[:, column["ring_mcp_abd"]] = -joints_deg[:, column["ring_mcp_abd"]]
    measured[:, column["little_mcp_abd"]] = (
        joints_deg[:, column["ring_mcp_abd"]] - joints_deg[:, column["little_mcp_abd"]]
    )
    measured[:, column["thumb_cmc_abd"]] += subject.coupling * joints_deg[:, column["thumb_cmc_flex"]]
    counts = measured / subject.gain + subject.offset
    return np.clip(np.round(counts), 0, 255)


def calibration_rows(subject: GloveSubject, cfg: GloveLab, rng: np.random.Generator) -> list[dict]:
    """The subject's calibration as its software estimates it: gains, offsets and coupling, each with a
    small error, written as rows (joint, sensor, gain, offset) of angle = sum gain * (count - offset)."""
    gain = subject.gain * (1.0 + rng.normal(0.0, cfg.calibration_gain_error, len(SENSORS)))
    offset = subject.offset + rng.normal(0.0, cfg.calibration_offset_counts, len(SENSORS))
    coupling = subject.coupling + rng.normal(0.0, 0.02)
    sensor = dict(zip(GLOVE_JOINTS, SENSOR_NAMES, strict=True))
    k = {j: i for i, j in enumerate(GLOVE_JOINTS)}

    def row(joint, joint_of_sensor, factor=1.0):
        i = k[joint_of_sensor]
        return {"subject": subject.name, "joint": joint, "sensor": sensor[joint_of_sensor],
                "gain": factor * gain[i], "offset": offset[i]}  # fmt: skip

    rows = []
    for joint in GLOVE_JOINTS:
        if joint == "thumb_cmc_abd":  # remove the thumb flexion the abduction sensor also feels
            rows += [row(joint, joint), row(joint, "thumb_cmc_flex", -coupling)]
        elif joint == "ring_mcp_abd":
            rows.append(row(joint, joint, -1.0))
        elif joint == "little_mcp_abd":  # ring's (relative to middle) minus ring-little
            rows += [row(joint, "ring_mcp_abd", -1.0), row(joint, joint, -1.0)]
        else:
            rows.append(row(joint, joint))
    return rows


def _dropouts(n: int, cfg: GloveLab, rng: np.random.Generator) -> np.ndarray:
    """(n, 18) mask of samples lost: short runs (1-6 frames) and a few long ones (0.3-0.6 s)."""
    lost = np.zeros((n, len(SENSORS)), dtype=bool)
    short_runs = rng.poisson(cfg.dropout_fraction * n * len(SENSORS) / 3.5)
    for _ in range(short_runs):
        start, sensor = rng.integers(n), rng.integers(len(SENSORS))
        lost[start : start + rng.integers(1, 7), sensor] = True
    for _ in range(rng.poisson(cfg.long_dropouts)):
        start, sensor = rng.integers(n), rng.integers(len(SENSORS))
        lost[start : start + int(rng.uniform(0.3, 0.6) * cfg.rate_hz), sensor] = True
    return lost


def object_shapes(objects: tuple[LabObject, ...], cfg: GloveLab, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Each object's own offset (26,) radians within its grasp type, shared by all subjects."""
    return {obj.name: np.deg2rad(rng.normal(0.0, cfg.object_deg, len(GABICCINI26))) for obj in objects}


def simulate_glove_session(
    subject: GloveSubject,
    objects: tuple[LabObject, ...],
    shapes: dict[str, np.ndarray],
    cfg: GloveLab,
    rng: np.random.Generator,
) -> GloveSession:
    lower, upper = human_limits(GABICCINI26)
    n_per = round(cfg.interval_s * cfg.rate_hz)
    t_local = np.arange(n_per) / cfg.rate_hz
    rest = np.clip(REST + np.deg2rad(rng.normal(0.0, 2.0, len(GABICCINI26))), lower, upper)
    blocks, truths, trials = [], [], []
    for k, obj_index in enumerate(rng.permutation(len(objects))):
        obj = objects[obj_index]
        kind = grasp_type(obj.grasp_type)
        coords = family_coordinates(obj, rng)
        noise = np.deg2rad(rng.normal(0.0, cfg.trial_noise_deg, len(GABICCINI26)))
        offset = subject.strategy[obj.grasp_type] + shapes[obj.name] + noise
        entry, final = kind.entry_and_final(coords, offset)
        timeline = GraspTimeline.sample(rng, cfg.picture_s, cfg.interval_s)
        angles = np.clip(timeline.trajectory(t_local, rest, entry, final), lower, upper)
        glove = glove_angles(angles)
        blocks.append(np.rad2deg(glove))
        start = k * cfg.interval_s
        truth = pd.DataFrame(glove, columns=list(GLOVE_JOINTS))
        truth.insert(0, "grasp_type", obj.grasp_type)
        truth.insert(0, "time_s", start + t_local)
        truth.insert(0, "frame", np.arange(n_per, dtype=np.int64))
        truth.insert(0, "trial", np.int64(k + 1))
        truths.append(truth)
        trials.append({"start_s": start, "end_s": start + cfg.interval_s, "object": obj.name, "label": obj.grasp_type})
    degrees = np.concatenate(blocks)
    counts = sensor_counts(subject, degrees)
    counts[_dropouts(len(counts), cfg, rng)] = np.nan
    truth = pd.concat(truths, ignore_index=True)
    truth.insert(0, "subject", subject.name)
    return GloveSession(subject.name, counts, np.arange(len(counts)) / cfg.rate_hz, pd.DataFrame(trials), truth)


def write_glove_log(path, session: GloveSession) -> None:
    """The glove software's log: headerless whitespace text, one row per packet: packet tick, time in
    seconds, then the 18 raw counts (``nan`` for a sensor that dropped out)."""
    ticks = np.arange(len(session.counts))
    with open(path, "w") as fh:
        for tick, t, row in zip(ticks, session.time_s, session.counts, strict=True):
            values = " ".join("nan" if np.isnan(v) else str(int(v)) for v in row)
            fh.write(f"{tick} {t:.4f} {values}\n")
