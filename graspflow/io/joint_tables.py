"""Tables of joint angles or raw glove sensor values: delimited text (with or without a header) and Parquet."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from graspflow.errors import InputError


def read_angle_table(path: str | Path, *, header: bool = True, delimiter: str | None = None) -> pd.DataFrame:
    """A table as in the file. Without a header, columns are numbered from 0. ``delimiter`` None: a comma
    for ``.csv``, a tab for ``.tsv``, any run of whitespace otherwise (the headerless text gloves log)."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
        if delimiter is None:
            delimiter = {".csv": ",", ".tsv": "\t"}.get(suffix, r"\s+")
        return pd.read_csv(path, sep=delimiter, header=0 if header else None, comment=None)
    except (ValueError, OSError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the table ({' '.join(str(exc).split())})") from exc
