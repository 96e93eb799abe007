"""Raw glove sensor values to joint angles: a calibration table per subject.

Each row ``(subject, joint, sensor, gain, offset)`` adds ``gain * (raw[sensor] - offset)`` to ``joint``, in
the source's angle units: one row per joint is CyberGlove-style gain and offset; several rows for one joint
express cross-coupled sensors (a thumb abduction read from the thumb-index and thumb-rotation sensors, an
absolute finger abduction from the relative abduction sensors between neighbours). Rows whose ``subject``
is empty (or a table without a subject column) apply to every subject that has no rows of its own for
that joint.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError

REQUIRED = ("joint", "sensor", "gain", "offset")


@dataclass(frozen=True)
class Calibration:
    rows: pd.DataFrame  # subject ("" = all), joint, sensor, gain, offset
    source: Path
    _matrices: dict = field(default_factory=dict, repr=False, compare=False)  # (subject, sensors) -> (G, b)

    @property
    def joints(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(self.rows["joint"]))

    def matrix(self, subject: str, sensors: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """(gain G (n_joints, n_sensors), bias b (n_joints,)) with angles = raw @ G.T - b for ``subject``."""
        key = (subject, tuple(sensors))
        if key not in self._matrices:
            self._matrices[key] = self._matrix(subject, sensors)
        return self._matrices[key]

    def _matrix(self, subject: str, sensors: list[str]) -> tuple[np.ndarray, np.ndarray]:
        sensor_index = {s: k for k, s in enumerate(sensors)}
        gains = np.zeros((len(self.joints), len(sensors)))
        bias = np.zeros(len(self.joints))
        for j, joint in enumerate(self.joints):
            rows = self.rows[self.rows["joint"] == joint]
            own = rows[rows["subject"] == subject]
            rows = own if len(own) else rows[rows["subject"] == ""]
            if rows.empty:
                raise InputError(f"{self.source}: no calibration of joint {joint} for subject {subject!r}")
            for sensor, gain, offset in rows[["sensor", "gain", "offset"]].itertuples(index=False):
                gains[j, sensor_index[sensor]] += gain
                bias[j] += gain * offset
        return gains, bias

    def apply(self, raw: pd.DataFrame, subject: str) -> pd.DataFrame:
        """Joint angles (source units) of ``raw`` sensor values (columns named as the sensors)."""
        sensors = list(raw.columns)
        gains, bias = self.matrix(subject, sensors)
        values = raw.to_numpy(np.float64)
        out = np.empty((len(values), len(self.joints)))
        for j in range(len(self.joints)):
            used = np.flatnonzero(gains[j])  # a sensor that dropped out spoils only the joints that read it
            out[:, j] = values[:, used] @ gains[j, used] - bias[j]
        return pd.DataFrame(out, columns=list(self.joints), index=raw.index)


def read_calibration(path: Path, sensors: list[str], known_joints: tuple[str, ...]) -> Calibration:
    """The calibration table at ``path`` (CSV or Parquet), checked against the configured sensor names."""
    try:
        table = pd.read_parquet(path) if path.suffix.lower() in (".parquet", ".pq") else pd.read_csv(path)
    except (ValueError, OSError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the calibration table ({exc})") from exc
    missing = [c for c in REQUIRED if c not in table.columns]
    if missing:
        raise InputError(
            f"{path}: the calibration table has no column(s) {', '.join(missing)}",
            hint="columns: subject (optional), joint, sensor, gain, offset",
        )
    rows = pd.DataFrame(
        {
            "subject": table["subject"].fillna("").astype(str) if "subject" in table.columns else "",
            "joint": table["joint"].astype(str),
            "sensor": table["sensor"].astype(str),
        }
    )
    for column in ("gain", "offset"):
        values = pd.to_numeric(table[column], errors="coerce")
        bad = ~np.isfinite(values.to_numpy(np.float64))
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise InputError(
                f"{path}: calibration row {row + 2}: {column} is not a finite number ({table[column].iloc[row]})"
            )
        rows[column] = values.to_numpy(np.float64)
    unknown = sorted(set(rows["joint"]) - set(known_joints))
    if unknown:
        raise InputError(f"{path}: calibration joint(s) {', '.join(unknown)} are not graspflow joint names")
    absent = sorted(set(rows["sensor"]) - set(sensors))
    if absent:
        raise InputError(
            f"{path}: calibration sensor(s) {', '.join(absent)} are not among the source's sensors",
            hint=f"the source names: {', '.join(sensors)}",
        )
    return Calibration(rows, path)
