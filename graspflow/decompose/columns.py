"""Equal and all-zero feature columns, fitted once by NMF with free components (exact: see
:func:`compress_columns`)."""

from __future__ import annotations

import numpy as np


def compress_columns(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """X without its all-zero columns and with equal columns merged: a column that occurs c times is kept
    once, times sqrt(c). Returns the compressed matrix, each original column's compressed column (-1 for a
    zero column) and the scale sqrt(c) of each compressed column.

    With the components free of constraints, NMF's objective separates over feature columns: the best
    loadings of a zero column are zero and equal columns have equal best loadings, and loadings w of a
    merged column stand for w / sqrt(c) in each of its copies with the same objective. Binary silhouettes
    and contact images repeat many columns (the lab's cups: 31,690 features, 11,686 distinct non-zero)."""
    nonzero = np.flatnonzero((X != 0).any(axis=0))
    columns = np.ascontiguousarray(X[:, nonzero].T) + 0.0  # + 0.0: -0.0 and 0.0 the same bytes
    # Equal columns found by their bytes in a hash table: linear in the matrix, where sorting the columns
    # (np.unique with axis=0) takes seconds at 31,690 x 413. Compressed columns in order of first occurrence.
    first_of: dict[bytes, int] = {}
    inverse = np.array([first_of.setdefault(column.tobytes(), len(first_of)) for column in columns], dtype=np.intp)
    counts = np.bincount(inverse, minlength=len(first_of))
    firsts = np.unique(inverse, return_index=True)[1]
    scale = np.sqrt(counts.astype(np.float64))
    where = np.full(X.shape[1], -1)
    where[nonzero] = inverse
    return np.ascontiguousarray(columns[firsts].T * scale), where, scale


def expand_components(W: np.ndarray, where: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Components over the compressed columns back over the original ones (zero where a column was zero)."""
    full = np.zeros((len(W), len(where)))
    kept = where >= 0
    full[:, kept] = (W / scale)[:, where[kept]]
    return full
