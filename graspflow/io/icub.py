"""The iCub Grasp Dataset text format (Soh, Su and Demiris, IROS 2012).

A file ``<object>_<n>.txt`` holds one grasp: a first line ``-10000``, then 7 lines per time slice:
the 9 hand encoders (joints 7-15, degrees), ``max(255 - reading)`` per fingertip (5 values), and the
12 taxel readings of each fingertip (thumb, index, middle, ring, little).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspflow.errors import InputError
from graspflow.hand.joints import ICUB9, ICUB_FINGERS, ICUB_TAXELS_PER_FINGERTIP

LINES_PER_SLICE = 7
MAX_ENCODER_DEG = 360.0  # no motor of the hand turns a full revolution
TAXEL_RANGE = (0.0, 255.0)  # 8-bit capacitive readings
FIRST_LINE = "-10000"
_FILE_NAME = re.compile(r"^(?P<object>.+)_(?P<repetition>\d+)$")


@dataclass(frozen=True)
class ICubGrasp:
    object: str
    repetition: int
    encoders_deg: np.ndarray  # (n_slices, 9), in ICUB9 order
    fingertip_contact: np.ndarray  # (n_slices, 5): max(255 - reading) per fingertip
    taxels: np.ndarray  # (n_slices, 5, 12) raw readings, 255 = no pressure
    source: Path


def read_icub_grasp(path: str | Path) -> ICubGrasp:
    path = Path(path)
    match = _FILE_NAME.match(path.stem)
    if not match:
        raise InputError(f"{path}: file name is not <object>_<trial>.txt as in the iCub Grasp Dataset")
    try:
        lines = [line.strip() for line in path.read_text().splitlines()]
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a text file ({exc})") from exc
    while lines and not lines[-1]:
        lines.pop()
    if not lines or lines[0] != FIRST_LINE:
        raise InputError(f"{path}: first line is not {FIRST_LINE} (not an iCub Grasp Dataset file?)")
    body = lines[1:]
    if not body or len(body) % LINES_PER_SLICE:
        raise InputError(f"{path}: {len(body)} data lines, expected a positive multiple of {LINES_PER_SLICE}")
    widths = (len(ICUB9), len(ICUB_FINGERS)) + (ICUB_TAXELS_PER_FINGERTIP,) * len(ICUB_FINGERS)
    parsed: list[list[np.ndarray]] = [[] for _ in widths]
    for number, line in enumerate(body):
        slot = number % LINES_PER_SLICE
        try:
            values = np.array(line.split(), dtype=np.float64)
        except ValueError as exc:
            raise InputError(f"{path}: line {number + 2} has a value that is not a number") from exc
        if values.size != widths[slot]:
            raise InputError(f"{path}: line {number + 2} has {values.size} values, expected {widths[slot]}")
        parsed[slot].append(values)
    encoders = np.vstack(parsed[0])
    contact = np.vstack(parsed[1])
    taxels = np.stack([np.vstack(parsed[2 + f]) for f in range(len(ICUB_FINGERS))], axis=1)
    _check_range(path, "encoder", encoders, (-MAX_ENCODER_DEG, MAX_ENCODER_DEG), ICUB9)
    _check_range(path, "fingertip contact", contact, TAXEL_RANGE, ICUB_FINGERS)
    flat = taxels.reshape(len(taxels), -1)  # (slices, fingers x taxels)
    _check_range(path, "taxel", flat, TAXEL_RANGE, ICUB_FINGERS, per=ICUB_TAXELS_PER_FINGERTIP)
    return ICubGrasp(match["object"], int(match["repetition"]), encoders, contact, taxels, path)


def _check_range(path: Path, what: str, values: np.ndarray, bounds, names, per: int = 1) -> None:
    """Every value is a finite reading within the sensor's range; the message names the first that is not."""
    low, high = bounds
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(values) | (values < low) | (values > high)
    if bad.any():
        row, column = (int(v[0]) for v in np.nonzero(bad))
        raise InputError(
            f"{path}: {what} value {values[row, column]:g} of {names[column // per]} at time slice {row} is outside "
            f"{low:g}..{high:g}"
        )


def find_icub_files(path: str | Path) -> list[Path]:
    """``path`` if a file, else the dataset's ``*.txt`` files sorted by object then trial number."""
    path = Path(path)
    if path.is_file():
        return [path]
    files = [p for p in path.glob("*.txt") if _FILE_NAME.match(p.stem) and p.name.lower() != "readme.txt"]
    if not files:
        raise InputError(f"{path}: no iCub Grasp Dataset files (<object>_<n>.txt) found")

    def key(p: Path) -> tuple[str, int]:
        m = _FILE_NAME.match(p.stem)
        return (m["object"], int(m["repetition"]))

    return sorted(files, key=key)


def write_icub_grasp(path: str | Path, encoders_deg: np.ndarray, taxels: np.ndarray) -> None:
    """Write one grasp in the iCub Grasp Dataset format (CRLF line ends, as the original files).

    ``encoders_deg`` (n, 9) in ICUB9 order; ``taxels`` (n, 5, 12) raw readings (255 = no pressure).
    The fingertip line is derived as the dataset defines it: max(255 - reading) per fingertip.
    """
    lines = [FIRST_LINE]
    for k in range(encoders_deg.shape[0]):
        lines.append(" ".join(f"{v:.6g}" for v in encoders_deg[k]) + " ")
        lines.append(" ".join(f"{v:.1f}" for v in (255.0 - taxels[k]).max(axis=1)))
        lines += [" ".join(f"{v:.1f}" for v in taxels[k, f]) for f in range(len(ICUB_FINGERS))]
    Path(path).write_bytes(("\r\n".join(lines) + "\r\n").encode())
