"""Generic marker CSV: one row per frame, three columns per marker, a column map from the config."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.io.markers import MarkerRecording, check_time_stamps, to_metres


def read_marker_csv(
    path: str | Path,
    *,
    columns: dict[str, tuple[str, str, str]],
    units: str,
    time_column: str | None = None,
    rate_hz: float | None = None,
    delimiter: str = ",",
) -> MarkerRecording:
    """Read markers from a CSV with ``columns`` = {marker: (x column, y column, z column)}.

    Time comes from ``time_column`` (seconds) or, without one, from ``rate_hz``.
    """
    path = Path(path)
    try:
        table = pd.read_csv(path, sep=delimiter)
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    needed = [c for triple in columns.values() for c in triple] + ([time_column] if time_column else [])
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise InputError(
            f"{path}: column(s) {', '.join(missing[:5])} named in the config are not in the file",
            hint=f"the file has: {', '.join(map(str, table.columns[:12]))}",
        )
    try:
        xyz = np.stack([table[list(triple)].to_numpy(np.float64) for triple in columns.values()], axis=1)
    except ValueError as exc:
        raise InputError(f"{path}: marker columns must be numbers ({exc})") from exc
    if time_column:
        time = pd.to_numeric(table[time_column], errors="coerce").to_numpy(np.float64)
        check_time_stamps(time, path)
        steps = np.diff(time)
        rate = float(1.0 / np.median(steps)) if steps.size else float("nan")
    else:
        assert rate_hz is not None
        rate = float(rate_hz)
        time = np.arange(len(table)) / rate
    return MarkerRecording(tuple(columns), to_metres(xyz, units, path), time, rate, path)
