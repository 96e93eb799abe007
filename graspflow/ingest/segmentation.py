"""Cut a recording into trials: whole file, fixed intervals, or a table of start/end times."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.ingest.config import FixedIntervals, Segmentation, TrialsTable, WholeFile


@dataclass(frozen=True)
class Segment:
    """Frames ``[start, stop)`` of a recording that form one trial, with the facts known about it."""

    start: int
    stop: int
    object: str | None = None
    intent: str | None = None
    label: str | None = None


def segment(time_s: np.ndarray, spec: Segmentation, source: Path) -> list[Segment]:
    if isinstance(spec, WholeFile):
        return [Segment(0, len(time_s))]
    if isinstance(spec, FixedIntervals):
        return _fixed(time_s, spec, source)
    if isinstance(spec, TrialsTable):
        return _from_table(time_s, spec, source)
    raise TypeError(f"unknown segmentation {spec!r}")


def _duration(time_s: np.ndarray) -> float:
    """Length of the recording including its last sample period."""
    if time_s.size < 2:
        return 0.0
    return float(time_s[-1] - time_s[0] + np.median(np.diff(time_s)))


def _fixed(time_s: np.ndarray, spec: FixedIntervals, source: Path) -> list[Segment]:
    if not np.isfinite(time_s).all():
        raise InputError(f"{source}: fixed-interval segmentation needs time stamps (set rate_hz or time_column)")
    t0 = float(time_s[0]) + spec.start_s
    available = int(np.floor((_duration(time_s) - spec.start_s) / spec.interval_s + 1e-9))
    count = spec.count if spec.count is not None else available
    if count > available or count <= 0:
        raise InputError(
            f"{source}: the recording lasts {_duration(time_s):.3f} s; {count or 1} interval(s) of "
            f"{spec.interval_s:g} s from {spec.start_s:g} s do not fit"
        )
    lists = {name: getattr(spec, name) for name in ("objects", "labels")}
    for name, values in lists.items():
        if values is not None and len(values) != count:
            raise InputError(f"{source}: {len(values)} {name} given for {count} intervals")
    bounds = np.searchsorted(time_s, t0 + spec.interval_s * np.arange(count + 1) - 1e-9)
    return [
        Segment(
            int(bounds[k]),
            int(bounds[k + 1]),
            object=lists["objects"][k] if lists["objects"] else None,
            label=lists["labels"][k] if lists["labels"] else None,
        )
        for k in range(count)
    ]


def _from_table(time_s: np.ndarray, spec: TrialsTable, source: Path) -> list[Segment]:
    path = spec.path
    try:
        table = pd.read_csv(path)
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable trials CSV ({exc})") from exc
    for column in ("start_s", "end_s"):
        if column not in table.columns:
            raise InputError(f"{path}: trials table has no '{column}' column (needs start_s, end_s)")
    if table.empty:
        raise InputError(f"{path}: the trials table has a header but no trials")
    starts = pd.to_numeric(table["start_s"], errors="coerce").to_numpy()
    ends = pd.to_numeric(table["end_s"], errors="coerce").to_numpy()
    if not (np.isfinite(starts).all() and np.isfinite(ends).all()):
        raise InputError(f"{path}: start_s and end_s must be numbers in every row")
    bad = np.flatnonzero(ends <= starts)
    if bad.size:
        raise InputError(f"{path}: row {bad[0] + 1}: end_s {ends[bad[0]]} is not after start_s {starts[bad[0]]}")
    order = np.argsort(starts, kind="stable")
    if np.any(starts[order][1:] < ends[order][:-1]):
        raise InputError(f"{path}: trials overlap in time; each frame may belong to one trial only")
    early = np.flatnonzero(starts < float(time_s[0]) - 1e-9)
    if early.size:
        raise InputError(
            f"{path}: row {early[0] + 1}: a trial starts at {starts[early[0]]:g} s, before {source.name} starts at "
            f"{float(time_s[0]):.6g} s"
        )
    end_of_recording = float(time_s[0]) + _duration(time_s)
    if ends.max() > end_of_recording + 1e-9:
        raise InputError(f"{path}: a trial ends at {ends.max():g} s but {source.name} ends at {end_of_recording:.6g} s")

    def text(row, column):
        value = row.get(column)
        return None if value is None or pd.isna(value) else str(value)

    segments = []
    for i in order:
        row = table.iloc[i]
        lo, hi = np.searchsorted(time_s, [starts[i] - 1e-9, ends[i] - 1e-9])
        segments.append(Segment(int(lo), int(hi), text(row, "object"), text(row, "intent"), text(row, "label")))
    return segments
