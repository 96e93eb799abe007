"""Joint-angle tables from other tools: CSV, Parquet, or a MATLAB ``.mat`` array (scipy.io)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.errors import InputError


def read_angle_table(path: str | Path) -> pd.DataFrame:
    """A CSV or Parquet table of joint angles, columns as in the file."""
    path = Path(path)
    try:
        if path.suffix.lower() == ".csv":
            return pd.read_csv(path)
        return pd.read_parquet(path)
    except (ValueError, OSError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read joint-angle table ({exc})") from exc


def read_mat_array(path: str | Path, variable: str) -> np.ndarray:
    """The 2-D numeric array ``variable`` of a MATLAB file (v4 to v7; v7.3 is HDF5 and not read here)."""
    import scipy.io

    path = Path(path)
    try:
        content = scipy.io.loadmat(path, variable_names=[variable])
    except NotImplementedError as exc:
        raise InputError(f"{path}: MATLAB v7.3 (HDF5) files are not supported", hint="save with -v7 in MATLAB") from exc
    except (ValueError, OSError, TypeError) as exc:
        raise InputError(f"{path}: not a readable MATLAB file ({exc})") from exc
    if variable not in content:
        names = [name for name in scipy.io.whosmat(path) if not name[0].startswith("__")]
        raise InputError(
            f"{path}: no variable '{variable}' in the MATLAB file",
            hint=f"it holds {', '.join(n[0] for n in names) or 'no arrays'}",
        )
    array = np.asarray(content[variable])
    if array.ndim != 2 or not np.issubdtype(array.dtype, np.number):
        raise InputError(
            f"{path}: '{variable}' is a {array.dtype} array of shape {array.shape}, expected frames x joints"
        )
    return array.astype(np.float64)
