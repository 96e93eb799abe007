"""Read every configured source and assemble the ingest tables.

Tables (all identity columns first, then wide value columns, SI units):

- ``markers``: one row per frame of a marker recording; ``<marker>_x/_y/_z`` float32 metres.
- ``keypoints``: one row per valid hand of a static grasp (ContactPose); ``<keypoint>_x/_y/_z`` metres.
- ``joint_angles``: one row per frame of an angle source (glove tables, robot logs); radians.
- ``tactile``: fingertip contact and taxel readings of robot logs that have them (iCub).
- ``trials``: one row per trial: what was grasped, how, and from which file (with its sha256).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspflow.errors import InputError
from graspflow.hand.joints import ICUB9, ICUB_FINGERS, ICUB_TAXELS_PER_FINGERTIP, OPENPOSE21
from graspflow.ingest.angles import ingest_joint_angles
from graspflow.ingest.config import (
    C3DSource,
    ContactPoseSource,
    CSVMarkerSource,
    ICubGraspSource,
    IngestConfig,
    JointAnglesSource,
    QualisysTSVSource,
    TRCSource,
)
from graspflow.ingest.segmentation import segment
from graspflow.ingest.tables import Block, Collector, assemble
from graspflow.io.artifacts import Table
from graspflow.io.c3d import read_c3d
from graspflow.io.contactpose import (
    find_annotation_files,
    read_contactpose_annotation,
    read_contactpose_index,
)
from graspflow.io.csv_markers import read_marker_csv
from graspflow.io.icub import find_icub_files, read_icub_grasp
from graspflow.io.markers import MarkerRecording, check_markers
from graspflow.io.opensim import read_trc
from graspflow.io.qualisys import read_qualisys_tsv

IDENTITY = ("subject", "session", "trial")
INGEST_TABLES = ("markers", "keypoints", "joint_angles", "tactile", "trials")
AXES = ("x", "y", "z")


@dataclass
class IngestResult:
    """What ``ingest`` produced: tables by artifact name, the files read, and a summary per source."""

    tables: dict[str, Table]
    inputs: dict[str, str]
    summary: list[str] = field(default_factory=list)


def ingest(config: IngestConfig, progress: Callable[[Iterator], Iterator] | None = None) -> IngestResult:
    """Read all sources of an ``ingest:`` section and build its tables (nothing is written here)."""
    collector = Collector()
    summary: list[str] = []
    sources = list(config.sources)
    iterator = progress(iter(sources)) if progress else iter(sources)
    for source in iterator:
        name = source.name or source.path.name
        if isinstance(source, C3DSource | QualisysTSVSource | CSVMarkerSource | TRCSource):
            summary.append(_ingest_markers(source, name, collector))
        elif isinstance(source, ContactPoseSource):
            summary.append(_ingest_contactpose(source, name, collector))
        elif isinstance(source, JointAnglesSource):
            summary.append(ingest_joint_angles(source, name, collector))
        elif isinstance(source, ICubGraspSource):
            summary.append(_ingest_icub(source, name, collector))
        else:  # pragma: no cover - the config union and this dispatch are kept in step
            raise TypeError(f"no reader for {source!r}")
    tables = assemble(collector)
    return IngestResult(tables, collector.inputs, summary)


# --- marker recordings ----------------------------------------------------------------------------
def _read_markers(source) -> tuple[MarkerRecording, str]:
    if isinstance(source, C3DSource):
        return read_c3d(source.path, units=source.units), source.units
    if isinstance(source, QualisysTSVSource):
        return read_qualisys_tsv(source.path, units=source.units), source.units
    if isinstance(source, TRCSource):
        return read_trc(source.path, units=source.units), source.units
    columns = source.columns or {
        marker: tuple(source.pattern.format(marker=marker, axis=axis) for axis in source.axes)
        for marker in source.markers
    }
    recording = read_marker_csv(
        source.path,
        columns=columns,
        units=source.units,
        time_column=source.time_column,
        rate_hz=source.rate_hz,
        delimiter=source.delimiter,
    )
    return recording, source.units


def _ingest_markers(source, name: str, out: Collector) -> str:
    if not source.path.is_file():
        raise InputError(f"{source.path}: expected a file, got a folder")
    recording, units = _read_markers(source)
    selected = source.markers if not isinstance(source, CSVMarkerSource) else None
    recording = recording.select(selected)
    check_markers(recording, units)
    subject = source.subject or source.path.stem
    segments = segment(recording.time_s, source.segmentation, source.path)
    for seg in segments:
        trial = out.new_trial(subject, source.session)
        frames = slice(seg.start, seg.stop)
        values = {
            f"{label}_{axis}": recording.positions_m[frames, m, a].astype(np.float32)
            for m, label in enumerate(recording.labels)
            for a, axis in enumerate(AXES)
        }
        out.blocks["markers"].append(Block((subject, source.session, trial), recording.time_s[frames], values))
        out.add_trial(
            name,
            source.kind,
            source.path,
            subject,
            source.session,
            trial,
            object=seg.object or source.object,
            intent=seg.intent or source.intent,
            label=seg.label or source.label,
            start_s=float(recording.time_s[seg.start]),
            end_s=float(recording.time_s[seg.stop - 1]) + 1.0 / recording.rate_hz,
            n_frames=seg.stop - seg.start,
            rate_hz=recording.rate_hz,
        )
    gaps = float(np.isnan(recording.positions_m).any(axis=2).mean())
    return (
        f"{name}: {recording.n_frames} frames x {len(recording.labels)} markers at {recording.rate_hz:g} Hz, "
        f"{len(segments)} trial(s), {100 * gaps:.1f} % marker samples missing"
    )


# --- ContactPose ----------------------------------------------------------------------------------
def _ingest_contactpose(source: ContactPoseSource, name: str, out: Collector) -> str:
    if source.subject is not None:
        raise InputError(f"{source.path}: ContactPose sources take the subject from each grasp; remove 'subject'")
    grasps = {}
    dropped = 0
    for path in find_annotation_files(source.path):
        grasp = read_contactpose_annotation(path)
        key = (grasp.participant, grasp.object, grasp.intent)
        if key in grasps:
            dropped += 1
            # Two schema versions of one grasp: keep the newer one, which has per-hand 'moving' flags.
            if grasps[key].has_moving_flags or not grasp.has_moving_flags:
                continue
        grasps[key] = grasp
    if source.index is not None:
        index = read_contactpose_index(source.index)
        known = set(index.itertuples(index=False, name=None))
        missing = [key for key in grasps if key not in known]
        if missing:
            p, o, i = missing[0]
            raise InputError(f"{source.index}: the index has no grasp participant {p}, {o}, {i}")
        out.file_hash(source.index)
    n_hands = 0
    for (participant, obj, intent), grasp in sorted(grasps.items()):
        subject = str(participant)
        hands = [h for h in grasp.hands if h.side in source.hands]
        if not hands:
            continue
        trial = out.new_trial(subject, source.session)
        for hand in hands:
            values = {
                f"{kp}_{axis}": np.array([hand.joints_m[k, a]], dtype=np.float32)
                for k, kp in enumerate(OPENPOSE21)
                for a, axis in enumerate(AXES)
            }
            extra = {"hand": hand.side, "moving": np.nan if hand.moving is None else float(hand.moving)}
            out.blocks["keypoints"].append(Block((subject, source.session, trial), np.array([np.nan]), values, extra))
            n_hands += 1
        out.add_trial(
            name,
            source.kind,
            grasp.source,
            subject,
            source.session,
            trial,
            object=obj,
            intent=intent,
            label=source.label,
            n_frames=1,
            hand="+".join(h.side for h in hands),
        )
    note = f", {dropped} duplicate file(s) of the same grasp skipped" if dropped else ""
    return f"{name}: {len(grasps)} grasp(s), {n_hands} valid hand(s) of 21 keypoints{note}"


# --- iCub Grasp Dataset ---------------------------------------------------------------------------
def _ingest_icub(source: ICubGraspSource, name: str, out: Collector) -> str:
    files = find_icub_files(source.path)
    subject = source.subject or "icub"
    rate = source.rate_hz or np.nan
    n_slices = 0
    kept = 0
    for path in files:
        grasp = read_icub_grasp(path)
        if source.objects is not None and grasp.object not in source.objects:
            continue
        trial = out.new_trial(subject, source.session)
        n = grasp.encoders_deg.shape[0]
        time = np.arange(n) / rate if np.isfinite(rate) else np.full(n, np.nan)
        ids = (subject, source.session, trial)
        angles = np.deg2rad(grasp.encoders_deg)
        out.blocks["joint_angles"].append(Block(ids, time, {j: angles[:, k] for k, j in enumerate(ICUB9)}))
        tactile = {f"{finger}_contact": grasp.fingertip_contact[:, f] for f, finger in enumerate(ICUB_FINGERS)}
        tactile.update(
            {
                f"{finger}_taxel{t:02d}": grasp.taxels[:, f, t]
                for f, finger in enumerate(ICUB_FINGERS)
                for t in range(ICUB_TAXELS_PER_FINGERTIP)
            }
        )
        out.blocks["tactile"].append(Block(ids, time, tactile))
        out.add_trial(
            name,
            source.kind,
            path,
            subject,
            source.session,
            trial,
            object=grasp.object,
            intent=source.intent,
            label=source.label,
            repetition=grasp.repetition,
            hand="right",
            joints=",".join(ICUB9),
            n_frames=n,
            rate_hz=rate,
            start_s=0.0 if np.isfinite(rate) else np.nan,
            end_s=n / rate if np.isfinite(rate) else np.nan,
        )
        n_slices += n
        kept += 1
    if kept == 0:
        raise InputError(f"{source.path}: no iCub grasp files left after the objects filter {source.objects}")
    out.joint_sets[name] = list(ICUB9)
    return f"{name}: {kept} grasp file(s), {n_slices} time slices of 9 encoders + 65 tactile values"


def source_files(config: IngestConfig) -> list[Path]:
    """Every file or folder the ingest section reads, in a stable order (for provenance and staleness): a
    ContactPose or iCub source's path, a file or a folder, is one input, hashed as a whole."""
    files: list[Path] = []
    for source in config.sources:
        if isinstance(source, ContactPoseSource):
            files.append(source.path)
            files += [source.index] if source.index else []
        elif isinstance(source, ICubGraspSource):
            files.append(source.path)
        else:
            files.append(source.path)
            table = getattr(getattr(source, "segmentation", None), "path", None)
            files += [table] if table else []
            files += [source.calibration] if isinstance(source, JointAnglesSource) and source.calibration else []
    return list(dict.fromkeys(files))
