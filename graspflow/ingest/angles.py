"""Joint-angle sources: tables, arrays and BVH files to the ``joint_angles`` table, through the joint set
each source records, its units (or its calibration from raw sensor values) and its gaps."""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.hand.joints import all_known_joints
from graspflow.ingest.calibration import read_calibration
from graspflow.ingest.config import JointAnglesSource
from graspflow.ingest.gaps import GapReport, fill_gaps
from graspflow.ingest.segmentation import segment
from graspflow.ingest.tables import Block, Collector
from graspflow.io.arrays import split_trials
from graspflow.io.bvh import read_bvh
from graspflow.io.joint_tables import read_angle_table
from graspflow.io.markers import check_time_stamps
from graspflow.io.matlab import read_matlab, variable_at
from graspflow.io.opensim import read_mot

# A glove's raw sensor counts (0-255, 0-1000, 0-4095) read as degrees reach far past any joint's range.
MAX_PLAUSIBLE_RAD = 2 * np.pi


@dataclass
class Piece:
    """A stretch of one source that becomes one trial (before gaps may split it)."""

    subject: str
    raw: pd.DataFrame  # columns: the source's mapping keys
    time_s: np.ndarray
    object: str | None = None
    label: str | None = None


@dataclass
class Reading:
    """What a source holds before conversion: its trials-to-be, rate (NaN: unknown), whether it carries its own
    time stamps, and the units of its values (deg or rad)."""

    pieces: list[Piece]
    rate_hz: float
    timed: bool
    units: str


def _names(source: JointAnglesSource) -> dict:
    """Source column -> joint (columns) or sensor (sensors) name."""
    mapping = source.mapping
    return dict(enumerate(mapping)) if isinstance(mapping, list) else dict(mapping)


def _check_joint_names(joints: list[str], where: str) -> None:
    known = all_known_joints()
    unknown = [j for j in joints if j not in known]
    if unknown:
        close = difflib.get_close_matches(unknown[0], known, n=1)
        names = ", ".join(repr(j) for j in unknown)
        raise InputError(
            f"{where}: {names} is not a graspflow joint name"
            if len(unknown) == 1
            else f"{where}: {names} are not graspflow joint names",
            hint=f"did you mean '{close[0]}'?" if close else "the joint names are listed in docs/joints.md",
        )


# --- reading ---------------------------------------------------------------------------------------
def _table(source: JointAnglesSource) -> tuple[pd.DataFrame, np.ndarray | None, float, str]:
    """The source's table, its time stamps (None: not given), its rate (NaN: unknown) and its angle units."""
    fmt, path = source.resolved_format, source.path
    units = source.units
    if fmt == "mot":
        storage = read_mot(path)
        if storage.in_degrees is not None and source.units is not None:
            declared = source.units == "deg"
            if declared != storage.in_degrees:
                header = "yes" if storage.in_degrees else "no"
                raise InputError(
                    f"{path}: units: {source.units} but the header says inDegrees={header}",
                    hint="remove units: the .mot header states them",
                )
        units = units or ("rad" if storage.in_degrees is False else "deg")  # OpenSim's default is degrees
        frame = storage.table
        time_column = source.time_column or ("time" if "time" in frame.columns and source.rate_hz is None else None)
    elif fmt == "bvh":
        motion = read_bvh(path)
        n = len(motion.channels)
        return motion.channels, np.arange(n) * motion.frame_time_s, 1.0 / motion.frame_time_s, "deg"
    else:
        frame = read_angle_table(path, header=source.header, delimiter=source.delimiter)
        time_column = source.time_column
    layout = [time_column, source.subject_column, source.trial_column, source.object_column, source.label_column]
    missing = [c for c in [*_names(source), *layout] if c is not None and c not in frame.columns]
    if missing:
        what = "column index(es)" if all(isinstance(c, int) for c in missing) else "column(s)"
        raise InputError(
            f"{path}: {what} {', '.join(map(str, missing))} named in the config are not in the file",
            hint=f"the file has {len(frame.columns)} columns: {', '.join(map(str, frame.columns[:12]))}"
            + (" ..." if len(frame.columns) > 12 else ""),
        )
    if len(frame) == 0:
        raise InputError(f"{path}: the joint-angle table has no rows")
    if time_column is not None:
        time = pd.to_numeric(frame[time_column], errors="coerce").to_numpy(np.float64)
        rate = float(1.0 / np.median(np.diff(time))) if len(time) > 1 else np.nan
        return frame, time, source.rate_hz or rate, units
    if source.rate_hz:
        return frame, np.arange(len(frame)) / source.rate_hz, float(source.rate_hz), units
    return frame, None, np.nan, units


def _table_pieces(source: JointAnglesSource) -> Reading:
    frame, time, rate, units = _table(source)
    keys = list(_names(source))
    timed = time is not None
    time = time if timed else np.full(len(frame), np.nan)
    default_subject = source.subject or source.path.stem
    pieces = []

    def first(column, rows, fallback):
        if column is None:
            return fallback
        value = frame[column].iloc[rows[0]]
        return fallback if pd.isna(value) else str(value)

    if source.trial_column is not None or source.subject_column is not None:
        if source.segmentation.kind != "whole":
            raise InputError(f"{source.path}: use either trial/subject columns or a segmentation, not both")
        groups = pd.DataFrame(
            {
                "subject": frame[source.subject_column].astype(str)
                if source.subject_column is not None
                else default_subject,
                "trial": frame[source.trial_column] if source.trial_column is not None else 0,
            }
        )
        for (subject, _), rows in groups.groupby(["subject", "trial"], sort=False):
            rows = rows.index.to_numpy()
            pieces.append(
                Piece(
                    str(subject),
                    frame.iloc[rows][keys].reset_index(drop=True),
                    time[rows],
                    first(source.object_column, rows, source.object),
                    first(source.label_column, rows, source.label),
                )
            )
        return Reading(pieces, rate, timed, units)
    for seg in segment(time, source.segmentation, source.path):
        if seg.stop > seg.start:
            rows = np.arange(seg.start, seg.stop)
            pieces.append(
                Piece(
                    default_subject,
                    frame.iloc[rows][keys].reset_index(drop=True),
                    time[rows],
                    first(source.object_column, rows, seg.object or source.object),
                    first(source.label_column, rows, seg.label or source.label),
                )
            )
    return Reading(pieces, rate, timed, units)


def _array_content(source: JointAnglesSource) -> tuple[object, dict]:
    """The configured array (or list of trial arrays) and the struct fields beside it."""
    path = source.path
    if source.resolved_format == "npz":
        try:
            with np.load(path, allow_pickle=False) as archive:
                names = list(archive.files)
                if source.variable not in names:
                    raise InputError(
                        f"{path}: no array '{source.variable}' in the .npz file", hint=f"it holds {', '.join(names)}"
                    )
                return archive[source.variable], {}
        except InputError:
            raise
        except Exception as exc:  # zipfile, zlib and numpy's format parser each fail in their own way
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise InputError(f"{path}: not a readable .npz file ({reason})") from exc
    value = variable_at(read_matlab(path), source.variable, path)
    if source.field is None:
        return value, {}
    if not isinstance(value, dict):
        raise InputError(f"{path}: '{source.variable}' is not a struct, so it has no field '{source.field}'")
    missing = [f for f in (source.field, source.subject_field, source.object_field, source.label_field) if f]
    missing = [f for f in missing if f not in value]
    if missing:
        raise InputError(
            f"{path}: the struct '{source.variable}' has no field(s) {', '.join(missing)}",
            hint=f"its fields: {', '.join(sorted(value))}",
        )
    return value[source.field], value


def _array_pieces(source: JointAnglesSource) -> Reading:
    content, fields = _array_content(source)
    path = source.path
    trials = split_trials(content, source.axes, path, f"'{source.variable}'")
    keys = list(_names(source))
    n_joints = {t.values.shape[1] for t in trials}
    needed = max(keys) + 1
    if min(n_joints) < needed:
        raise InputError(
            f"{path}: '{source.variable}' has {min(n_joints)} entries along its joint axis but the config "
            f"names {needed}",
            hint=f"axes {source.axes}: is the joint axis right?",
        )

    def per_trial(name: str | None, index: int | None) -> str | None:
        """A struct array's field for one trial (a struct of one element holds the value itself)."""
        if name is None:
            return None
        values = fields[name]
        if not isinstance(values, list):
            return str(values)
        if index is None or index >= len(values):
            raise InputError(f"{path}: the field '{name}' has {len(values)} entries, fewer than the trials")
        return str(values[index])

    n_subjects = 1 + max((t.subject_index or 0) for t in trials)
    if source.subjects is not None and len(source.subjects) != n_subjects:
        raise InputError(f"{path}: {len(source.subjects)} subjects are named but the subject axis has {n_subjects}")
    rate = float(source.rate_hz) if source.rate_hz else np.nan
    pieces = []
    for trial in trials:
        if trial.subject_index is not None:
            names = source.subjects or [f"{source.subject or path.stem}_{k + 1}" for k in range(n_subjects)]
            subject = names[trial.subject_index]
        else:
            subject = per_trial(source.subject_field, trial.trial_index) or source.subject or path.stem
        values = pd.DataFrame(trial.values[:, keys], columns=keys)
        n = len(values)
        time = np.arange(n) / rate if np.isfinite(rate) else np.full(n, np.nan)
        obj = per_trial(source.object_field, trial.trial_index) or source.object
        label = per_trial(source.label_field, trial.trial_index) or source.label
        for seg in segment(time, source.segmentation, path):
            if seg.stop > seg.start:
                rows = slice(seg.start, seg.stop)
                part = values.iloc[rows].reset_index(drop=True)
                pieces.append(Piece(subject, part, time[rows], seg.object or obj, seg.label or label))
    return Reading(pieces, rate, False, source.units)


def read_pieces(source: JointAnglesSource) -> Reading:
    """Every trial-to-be of the source, with its rate, time stamps and units."""
    if source.resolved_format in ("mat", "npz"):
        return _array_pieces(source)
    return _table_pieces(source)


# --- converting -------------------------------------------------------------------------------------
def _numeric(raw: pd.DataFrame, where) -> pd.DataFrame:
    try:
        return raw.apply(pd.to_numeric).astype(np.float64)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{where}: joint-angle columns must be numbers ({' '.join(str(exc).split())})") from exc


def to_radians(source: JointAnglesSource, pieces: list[Piece], units: str) -> tuple[list[str], list[pd.DataFrame]]:
    """Each piece's joint angles in radians, in the source's joint order."""
    names = _names(source)
    path = source.path
    calibration = None
    if source.sensors is not None:
        calibration = read_calibration(source.calibration, list(names.values()), all_known_joints())
        joints = list(calibration.joints)
    else:
        joints = list(names.values())
        _check_joint_names(joints, str(path))
        repeated = sorted({j for j in joints if joints.count(j) > 1})
        if repeated:
            raise InputError(f"{path}: joint(s) {', '.join(repeated)} are mapped from more than one column")
    stray = sorted((set(source.scale) | set(source.offset)) - set(joints))
    if stray:
        raise InputError(f"{path}: scale/offset name joint(s) {', '.join(stray)} that the source does not record")
    to_rad = np.pi / 180.0 if units == "deg" else 1.0
    scale = np.array([source.scale.get(j, 1.0) for j in joints])
    offset = np.array([source.offset.get(j, 0.0) for j in joints])
    converted = []
    for piece in pieces:
        raw = _numeric(piece.raw, path).rename(columns=names)
        angles = calibration.apply(raw, piece.subject) if calibration is not None else raw[joints]
        converted.append(pd.DataFrame((angles.to_numpy() * scale + offset) * to_rad, columns=joints))
    everything = np.vstack([a.to_numpy() for a in converted]) if converted else np.empty((0, len(joints)))
    never = [j for k, j in enumerate(joints) if not np.isfinite(everything[:, k]).any()]
    if never:
        raise InputError(f"{path}: joint(s) {', '.join(never)} have no value (NaN) in any frame")
    infinite = np.isinf(everything)
    if infinite.any():
        frame, joint = (int(v[0]) for v in np.nonzero(infinite))
        raise InputError(f"{path}: joint {joints[joint]} has an infinite value at frame {frame} (a gap is NaN)")
    peak = np.nanmax(np.abs(everything), initial=0.0)
    if peak > MAX_PLAUSIBLE_RAD:
        shown = f"{np.rad2deg(peak):.4g} deg" if units == "deg" else f"{peak:.4g} rad"
        if units == "rad" and peak <= 360.0:
            hint = "are degrees declared as radians? set units: deg for this source"
        else:  # too large even as degrees: raw sensor counts
            hint = "raw sensor values need scale/offset, or sensors with a calibration table"
        raise InputError(f"{path}: angles up to {shown} are not joint angles", hint=hint)
    return joints, converted


# --- into the tables ----------------------------------------------------------------------------------
def ingest_joint_angles(source: JointAnglesSource, name: str, out: Collector) -> str:
    reading = read_pieces(source)
    pieces, rate, timed = reading.pieces, reading.rate_hz, reading.timed
    joints, angles = to_radians(source, pieces, reading.units)
    period = 1.0 / rate if np.isfinite(rate) else 0.0
    gaps = GapReport()
    n_frames, n_trials = 0, 0
    for piece, values in zip(pieces, angles, strict=True):
        if timed:
            check_time_stamps(piece.time_s, source.path)
        filled, parts, report = fill_gaps(values.to_numpy(), joints, source.gaps.max_frames, source.gaps.longer)
        gaps.add(report)
        n_frames += len(values)
        for rows in parts:
            trial = out.new_trial(piece.subject, source.session)
            time = piece.time_s[rows]
            block = {joint: filled[rows, j] for j, joint in enumerate(joints)}
            out.blocks["joint_angles"].append(Block((piece.subject, source.session, trial), time, block))
            out.add_trial(
                name,
                source.kind,
                source.path,
                piece.subject,
                source.session,
                trial,
                object=piece.object,
                intent=source.intent,
                label=piece.label,
                start_s=float(time[0]),
                end_s=float(time[-1] + period),
                n_frames=len(rows),
                rate_hz=rate,
                joints=",".join(joints),
            )
            n_trials += 1
    out.joint_sets[name] = joints
    if source.calibration is not None:
        out.file_hash(source.calibration)
    how = f"{len(_names(source))} sensors calibrated to " if source.sensors is not None else ""
    return (
        f"{name}: {n_frames} frames x {how}{len(joints)} joints, {n_trials} trial(s); "
        f"gaps: {gaps.describe(source.gaps.max_frames)}"
    )
