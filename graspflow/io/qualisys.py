"""Qualisys Track Manager TSV exports of 3-D marker trajectories.

Layout: a header block of ``KEY<TAB>value...`` lines (``NO_OF_FRAMES``, ``FREQUENCY``,
``MARKER_NAMES``, ...), then optionally a ``Frame<TAB>Time<TAB><marker> X...`` column line, then one
line per frame with X Y Z in millimetres per marker. Missing markers are ``nan`` (current exports)
or ``0.000 0.000 0.000`` (older exports).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.io.markers import MarkerRecording, check_rate, check_time_stamps, to_metres

_MAX_HEADER_LINES = 200


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_qualisys_header(path: Path) -> tuple[dict[str, list[str]], list[str] | None, int]:
    """Header keys, the column line (if any) and the number of lines before the first frame."""
    header: dict[str, list[str]] = {}
    columns = None
    with open(path, encoding="utf-8", errors="replace") as stream:
        for number, line in enumerate(stream):
            fields = line.rstrip("\r\n").split("\t")
            if fields and _is_number(fields[0]):
                return header, columns, number
            if number >= _MAX_HEADER_LINES:
                break
            if fields[0] == "Frame":
                columns = fields
            elif fields[0]:
                header[fields[0].strip()] = [f.strip() for f in fields[1:]]
    raise InputError(f"{path}: no frame data found (not a Qualisys TSV export?)")


def read_qualisys_tsv(path: str | Path, *, units: str = "auto") -> MarkerRecording:
    """Read a Qualisys TSV 3-D export in metres (Qualisys writes millimetres)."""
    path = Path(path)
    try:
        header, columns, skip = read_qualisys_header(path)
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a text file ({exc})") from exc
    if "MARKER_NAMES" not in header:
        raise InputError(f"{path}: no MARKER_NAMES line in the header (not a Qualisys TSV export?)")
    labels = tuple(name for name in header["MARKER_NAMES"] if name)
    try:
        rate = float(header["FREQUENCY"][0])
    except (KeyError, IndexError, ValueError) as exc:
        raise InputError(f"{path}: no valid FREQUENCY in the header") from exc
    check_rate(rate, path, "the header's FREQUENCY")
    has_frame_time = columns is not None and columns[:2] == ["Frame", "Time"]
    n_lead = 2 if has_frame_time else 0
    try:
        table = pd.read_csv(
            path,
            sep="\t",
            header=None,
            skiprows=skip,
            dtype=np.float64,
            na_values=["nan", "NaN", ""],
            engine="c",
        )
    except (ValueError, pd.errors.ParserError) as exc:
        raise InputError(f"{path}: malformed frame data after line {skip} ({exc})") from exc
    values = table.to_numpy(dtype=np.float64, copy=True)
    # A trailing tab makes an empty last column.
    if values.shape[1] == n_lead + 3 * len(labels) + 1 and np.isnan(values[:, -1]).all():
        values = values[:, :-1]
    if values.shape[1] != n_lead + 3 * len(labels):
        raise InputError(
            f"{path}: {values.shape[1]} columns per frame, expected {n_lead + 3 * len(labels)} "
            f"for {len(labels)} markers"
        )
    declared = header.get("NO_OF_FRAMES", [""])[0]
    if declared.isdigit() and int(declared) != values.shape[0]:
        raise InputError(f"{path}: header declares {declared} frames but {values.shape[0]} are present (truncated?)")
    xyz = values[:, n_lead:].reshape(values.shape[0], len(labels), 3)
    xyz[(xyz == 0.0).all(axis=2)] = np.nan  # older exports write a gap as 0 0 0
    time = values[:, 1] if has_frame_time else np.arange(values.shape[0]) / rate
    check_time_stamps(time, path)
    return MarkerRecording(labels, to_metres(xyz, "mm" if units == "auto" else units, path), time, rate, path)
