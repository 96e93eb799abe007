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
# The largest motion-capture halls are some tens of metres across: a coordinate farther from the origin
# is a corrupt value (flipped bytes, an overflowed export), not a marker.
CAPTURE_VOLUME_M = 100.0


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


def check_rate(rate_hz: float, source: Path, field: str) -> float:
    """A frame rate must be a positive finite number: time stamps and gap lengths are derived from it."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"{source}: {field} is {rate_hz:g}, expected a positive frame rate")
    return float(rate_hz)


def check_markers(recording: MarkerRecording, declared_units: str) -> None:
    """Reject recordings no fit could use: no frames, repeated labels, values that are neither a coordinate
    nor a gap, a marker never seen, an implausible hand size."""
    source = recording.source
    if recording.n_frames == 0:
        raise InputError(f"{source}: the recording has zero frames")
    check_rate(recording.rate_hz, source, "the frame rate")
    repeated = sorted({label for label in recording.labels if recording.labels.count(label) > 1})
    if repeated:
        columns = [k + 1 for k, label in enumerate(recording.labels) if label == repeated[0]]
        raise InputError(
            f"{source}: marker label {repeated[0]!r} is used by markers {', '.join(map(str, columns))}; "
            "each marker needs its own label"
        )
    _check_coordinates(recording)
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
    _check_capture_volume(recording)


def _check_coordinates(recording: MarkerRecording) -> None:
    """NaN is a gap; an infinite coordinate, or one beyond any capture volume, is a corrupt value. The
    span check runs first, so that millimetres declared as metres get their own message."""
    xyz = recording.positions_m
    infinite = np.isinf(xyz).any(axis=2)
    if infinite.any():
        frame, marker = (int(v[0]) for v in np.nonzero(infinite))
        raise InputError(
            f"{recording.source}: marker {recording.labels[marker]} has an infinite coordinate at frame {frame} "
            "(a gap is NaN)"
        )


def _check_capture_volume(recording: MarkerRecording) -> None:
    with np.errstate(invalid="ignore"):
        far = (np.abs(recording.positions_m) > CAPTURE_VOLUME_M).any(axis=2)
    if far.any():
        frame, marker = (int(v[0]) for v in np.nonzero(far))
        value = float(np.abs(recording.positions_m[frame, marker]).max())
        raise InputError(
            f"{recording.source}: marker {recording.labels[marker]} is {value:.3g} m from the origin at frame "
            f"{frame}, beyond any capture volume ({CAPTURE_VOLUME_M:g} m): a corrupt value"
        )


def median_marker_span_m(positions_m: np.ndarray, max_frames: int = 2000) -> float:
    """Median over frames of the diagonal of the box that holds all visible markers."""
    step = max(1, positions_m.shape[0] // max_frames)
    sample = positions_m[::step]
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN frames give NaN, dropped below
        lo = np.nanmin(sample, axis=1)
        hi = np.nanmax(sample, axis=1)
        diagonal = np.sqrt(np.sum((hi - lo) ** 2, axis=1))  # a corrupt 1e308 overflows to inf, refused later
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
