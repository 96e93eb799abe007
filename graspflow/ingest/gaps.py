"""Gaps in joint-angle recordings (glove dropouts, NaN samples): counted per joint, short ones filled by
linear interpolation, longer ones (and those at a trial's ends, which have no second neighbour) either
split the trial there or have their frames dropped.

A joint with no value in any frame of a trial is not a gap: the trial's source does not record it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class GapReport:
    interpolated: dict[str, int] = field(default_factory=dict)  # joint -> short gaps filled
    long: dict[str, int] = field(default_factory=dict)  # joint -> long (or end) gaps
    frames_removed: int = 0
    extra_pieces: int = 0  # trials created by splitting

    def add(self, other: GapReport) -> None:
        for mine, theirs in ((self.interpolated, other.interpolated), (self.long, other.long)):
            for joint, n in theirs.items():
                mine[joint] = mine.get(joint, 0) + n
        self.frames_removed += other.frames_removed
        self.extra_pieces += other.extra_pieces

    def describe(self, max_frames: int) -> str:
        if not self.interpolated and not self.long:
            return "no gaps"

        def per_joint(counts: dict[str, int]) -> str:
            ranked = sorted(counts.items(), key=lambda kv: -kv[1])
            shown = ", ".join(f"{j} {n}" for j, n in ranked[:4])
            return shown + (f" and {len(ranked) - 4} more joints" if len(ranked) > 4 else "")

        parts = []
        if self.interpolated:
            n = sum(self.interpolated.values())
            parts.append(f"{n} gap(s) of up to {max_frames} frames interpolated ({per_joint(self.interpolated)})")
        if self.long:
            n = sum(self.long.values())
            what = f", {self.extra_pieces} more trial(s) from splitting" if self.extra_pieces else ""
            parts.append(
                f"{n} longer or end gap(s) ({per_joint(self.long)}): {self.frames_removed} frames removed{what}"
            )
        return "; ".join(parts)


def _runs(missing: np.ndarray) -> np.ndarray:
    """[start, stop) of each run of True."""
    edges = np.flatnonzero(np.diff(np.r_[0, missing.astype(np.int8), 0]))
    return edges.reshape(-1, 2)


def fill_gaps(
    values: np.ndarray, joints: list[str] | tuple[str, ...], max_frames: int, longer: str
) -> tuple[np.ndarray, list[np.ndarray], GapReport]:
    """Interpolate the short gaps of one trial's (n_frames, n_joints) angles; return the filled values,
    the frame indices of each piece to keep (one piece unless ``longer == "split"`` cut it), and the counts."""
    values = np.array(values, dtype=np.float64, copy=True)
    n = len(values)
    report = GapReport()
    remove = np.zeros(n, dtype=bool)
    frames = np.arange(n)
    for j, joint in enumerate(joints):
        column = values[:, j]
        missing = ~np.isfinite(column)
        if not missing.any() or missing.all():
            continue  # complete, or not recorded in this trial
        for start, stop in _runs(missing):
            interior = start > 0 and stop < n
            if interior and stop - start <= max_frames:
                column[start:stop] = np.interp(frames[start:stop], [start - 1, stop], column[[start - 1, stop]])
                report.interpolated[joint] = report.interpolated.get(joint, 0) + 1
            else:
                remove[start:stop] = True
                report.long[joint] = report.long.get(joint, 0) + 1
    report.frames_removed = int(remove.sum())
    kept = np.flatnonzero(~remove)
    if longer == "split" and remove.any():
        pieces = [frames[a:b] for a, b in _runs(~remove) if b - a >= 2]
        report.extra_pieces = max(len(pieces) - 1, 0)
        report.frames_removed = n - sum(len(p) for p in pieces)
    else:
        pieces = [kept] if len(kept) >= 2 else []
    return values, pieces, report
