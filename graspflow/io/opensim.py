"""OpenSim's text formats: ``.trc`` marker trajectories and ``.mot``/``.sto`` storage files (joint angles).

Layouts as OpenSim documents them:

- ``.trc``: a ``PathFileType`` line; a line of header names (``DataRate CameraRate NumFrames NumMarkers
  Units ...``) and one of their values; ``Frame# Time`` followed by each marker name (then two empty
  fields); ``X1 Y1 Z1 X2 ...``; then tab-separated rows, empty fields where a marker was not seen.
- ``.mot``/``.sto``: ``key=value`` header lines (``inDegrees=yes``) up to ``endheader``, a line of column
  names (``time`` first), then the rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.io.markers import MarkerRecording, check_rate, check_time_stamps, to_metres


def _lines(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8", errors="strict").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file ({exc})") from exc


def _number(text: str) -> float:
    text = text.strip()
    return float(text) if text else np.nan


def read_trc(path: str | Path, units: str = "auto") -> MarkerRecording:
    """Markers of a ``.trc`` file, in metres (its ``Units`` field, unless ``units`` overrides it)."""
    path = Path(path)
    lines = _lines(path)
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise InputError(f"{path}: not a TRC file (its first line must start with PathFileType)")
    keys = lines[1].split("\t")
    values = lines[2].split("\t")
    header = {k.strip(): v.strip() for k, v in zip(keys, values, strict=False)}
    try:
        n_markers = int(header["NumMarkers"])
        rate = float(header["DataRate"])
    except (KeyError, ValueError) as exc:
        raise InputError(f"{path}: TRC header lacks a numeric NumMarkers and DataRate ({exc})") from exc
    check_rate(rate, path, "the header's DataRate")
    file_units = header.get("Units", "").lower()
    chosen = file_units if units == "auto" else units
    if chosen not in ("mm", "m"):
        raise InputError(f"{path}: TRC units {file_units!r} are not mm or m", hint="set units: mm or m")
    names = [n.strip() for n in lines[3].split("\t")[2:] if n.strip()]
    if len(names) != n_markers:
        raise InputError(f"{path}: the header names {len(names)} markers but NumMarkers is {n_markers}")
    rows = [line for line in lines[5:] if line.strip()]
    declared = header.get("NumFrames", "")
    if declared.isdigit() and int(declared) != len(rows):
        raise InputError(
            f"{path}: the header declares NumFrames {declared} but {len(rows)} frames are present (truncated?)"
        )
    width = 2 + 3 * n_markers
    data = np.full((len(rows), width), np.nan)
    for r, line in enumerate(rows):
        fields = line.split("\t")
        if len(fields) > width and any(f.strip() for f in fields[width:]):
            raise InputError(f"{path}: data row {r + 1} has {len(fields)} fields, expected {width}")
        try:
            data[r, : min(len(fields), width)] = [_number(f) for f in fields[:width]]
        except ValueError as exc:
            raise InputError(f"{path}: data row {r + 1} is not numeric ({exc})") from exc
    time = data[:, 1]
    check_time_stamps(time, path)
    xyz = data[:, 2:].reshape(len(rows), n_markers, 3)
    return MarkerRecording(tuple(names), to_metres(xyz, chosen, path), time, rate, path)


@dataclass(frozen=True)
class Storage:
    """The columns of a ``.mot``/``.sto`` file and what its header says about angles."""

    table: pd.DataFrame
    in_degrees: bool | None  # None: the header does not say


def read_mot(path: str | Path) -> Storage:
    path = Path(path)
    lines = _lines(path)
    end = next((k for k, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise InputError(f"{path}: not an OpenSim storage file (no 'endheader' line)")
    header = {}
    for line in lines[:end]:
        if "=" in line:
            key, value = line.split("=", 1)
            header[key.strip().lower()] = value.strip().lower()
    in_degrees = {"yes": True, "no": False}.get(header.get("indegrees", ""))
    body = [line for line in lines[end + 1 :] if line.strip()]
    if not body:
        raise InputError(f"{path}: no column names after 'endheader'")
    names = body[0].split("\t") if "\t" in body[0] else body[0].split()
    names = [n.strip() for n in names]
    try:
        values = np.array([[float(v) for v in line.split()] for line in body[1:]], dtype=np.float64)
    except ValueError as exc:
        raise InputError(f"{path}: a data row is not numeric ({exc})") from exc
    if len(body) > 1 and values.shape[1] != len(names):
        raise InputError(f"{path}: rows have {values.shape[1]} values but the file names {len(names)} columns")
    return Storage(pd.DataFrame(values.reshape(-1, len(names)), columns=names), in_degrees)
