"""MATLAB files of every version: v4-v7 through scipy.io, v7.3 (HDF5) through h5py, both by pymatreader.

pymatreader gives one representation for both: numeric arrays as numpy arrays in MATLAB's axis order,
structs as dicts, struct arrays as dicts of lists (one entry per element), cell arrays as lists.
"""

from __future__ import annotations

from pathlib import Path

from graspflow.errors import InputError


def read_matlab(path: str | Path) -> dict:
    """The variables of a MATLAB file (names starting with ``__`` are file metadata and left out)."""
    from pymatreader import read_mat

    path = Path(path)
    try:
        content = read_mat(str(path))
    except Exception as exc:  # scipy.io and h5py fail on corrupt files with many exception types
        raise InputError(f"{path}: not a readable MATLAB file ({' '.join(str(exc).split())})") from exc
    return {name: value for name, value in content.items() if not name.startswith("__")}


def variable_at(content: dict, variable: str, path: Path) -> object:
    """The value at a dotted ``variable`` path (``session.trials``) through nested structs."""
    value: object = content
    walked: list[str] = []
    for name in variable.split("."):
        if not isinstance(value, dict) or name not in value:
            where = ".".join(walked) or "the file"
            names = sorted(value) if isinstance(value, dict) else []
            raise InputError(
                f"{path}: no variable '{'.'.join([*walked, name])}' in the MATLAB file",
                hint=f"{where} holds {', '.join(names) or 'no named fields'}",
            )
        value = value[name]
        walked.append(name)
    return value
