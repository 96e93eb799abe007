"""A marker recording as the readers return it, and the checks every marker source gets."""

from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspflow.errors import InputError

MM_PER_M = 1000.0
# A frame of hand (and arm) markers spans a few decimetres. Far outside this band the unit is wrong.
PLAUSIBLE_SPAN_M = (0.02, 3.0)


@dataclass(frozen=True)
class MarkerRecording:
    """Marker trajectories in metres.

    Attributes
    ----------
    labels : tuple of str, length n_markers
    positions_m : ndarray of shape (n_frames, n_markers, 3), NaN where a marker was not seen
    time_s : ndarray of shape (n_frames,), strictly increasing
    rate_hz : float
    source : Path
    """

    labels: tuple[str, ...]
    positions_m: np.ndarray
    time_s: np.ndarray
    rate_hz: float
    source: Path

    @property
    def n_frames(self) -> int:
        return self.positions_m.shape[0]

    def select(self, names: list[str] | None) -> MarkerRecording:
        """Keep only ``names`` (in that order); a name the file lacks is an error with close matches."""
        if names is None:
            return self
        missing = [n for n in names if n not in self.labels]
        if missing:
            close = difflib.get_close_matches(missing[0], self.labels, n=1)
            hint = f"did you mean '{close[0]}'?" if close else f"the file has: {', '.join(self.labels[:12])}"
            raise InputError(
                f"{self.source}: marker(s) {', '.join(missing)} named in the config are not in the file",
                hint=hint,
            )
        index = [self.labels.index(n) for n in names]
        return MarkerRecording(tuple(names), self.positions_m[:, index], self.time_s, self.rate_hz, self.source)


def check_time_stamps(time_s: np.ndarray, source: Path) -> None:
    """Time must increase strictly: a repeat or a step back means a corrupt or concatenated export."""
    if time_s.size == 0:
        return
    if not np.all(np.isfinite(time_s)):
        bad = int(np.flatnonzero(~np.isfinite(time_s))[0])
        raise InputError(f"{source}: time stamp of frame {bad} is not a number")
    steps = np.diff(time_s)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        kind = "duplicate" if steps[i] == 0 else "non-monotonic"
        raise InputError(
            f"{source}: {kind} time stamp at frame {i + 1} (t={time_s[i + 1]:.6g} s after t={time_s[i]:.6g} s)"
        )


def check_markers(recording: MarkerRecording, declared_units: str) -> None:
    """Reject recordings no fit could use: no frames, a marker never seen, an implausible hand size."""
    source = recording.source
    if recording.n_frames == 0:
        raise InputError(f"{source}: the recording has zero frames")
    seen = np.isfinite(recording.positions_m).all(axis=2)
    never = [label for label, column in zip(recording.labels, seen.T, strict=True) if not column.any()]
    if never:
        raise InputError(
            f"{source}: marker {never[0]} is missing (NaN) in every frame"
            + (f" (and {len(never) - 1} more)" if len(never) > 1 else ""),
            hint="drop it from the 'markers' list of this source",
        )
    span = median_marker_span_m(recording.positions_m)
    low, high = PLAUSIBLE_SPAN_M
    if np.isfinite(span) and span > high:
        raise InputError(
            f"{source}: implausible hand size: the markers span {span:.4g} m in a typical frame "
            f"(declared units: {declared_units}); are millimetres declared as metres?",
            hint="set units: mm for this source",
        )
    if np.isfinite(span) and span < low and recording.positions_m.shape[1] >= 3:
        raise InputError(
            f"{source}: implausible hand size: the markers span {span * MM_PER_M:.3g} mm in a typical frame "
            f"(declared units: {declared_units}); are metres declared as millimetres?",
            hint="set units: m for this source",
        )


def median_marker_span_m(positions_m: np.ndarray, max_frames: int = 2000) -> float:
    """Median over frames of the diagonal of the box that holds all visible markers."""
    step = max(1, positions_m.shape[0] // max_frames)
    sample = positions_m[::step]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN frames give NaN, dropped below
        lo = np.nanmin(sample, axis=1)
        hi = np.nanmax(sample, axis=1)
    diagonal = np.linalg.norm(hi - lo, axis=1)
    diagonal = diagonal[np.isfinite(diagonal)]
    return float(np.median(diagonal)) if diagonal.size else float("nan")


def to_metres(values: np.ndarray, units: str, source: Path) -> np.ndarray:
    units = units.strip().lower()
    if units == "mm":
        return values / MM_PER_M
    if units == "m":
        return values
    if units == "cm":
        return values / 100.0
    raise InputError(f"{source}: unknown length unit {units!r} (expected mm, cm or m)")
