"""The artifact store: every Parquet read and write in graspflow goes through here.

Layout and rules (README, "Artifacts"):

- one table per file, ``<run_dir>/<stage>/<table>.parquet``, written with zstd and byte-stream-split
  encoding for float columns (it makes float32 marker positions compress about twice as well);
- provenance as JSON under the schema metadata key ``graspflow``;
- all outputs of one stage (tables, figures, files) are committed together by
  :mod:`graspflow.io.commit` (which builds on this module), so a failing or killed stage leaves the previous
  artifacts unchanged.
"""

from __future__ import annotations

import json
import os
import secrets
import sys
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from graspflow.errors import ArtifactError

METADATA_KEY = b"graspflow"
PARQUET_SUFFIX = ".parquet"


@dataclass(frozen=True)
class Column:
    """Unit and meaning of one column, stored with the artifact."""

    unit: str
    meaning: str = ""


@dataclass(frozen=True)
class Provenance:
    """What produced an artifact, enough to decide whether it is stale.

    ``inputs`` maps each input (an upstream artifact or a source recording) to its sha256;
    ``outputs`` lists every table the stage wrote in the same commit, so a partial set is detectable,
    and ``files`` the sha256 of every figure and other file of that commit (relative paths).
    """

    stage: str
    graspflow_version: str
    code_version: str
    config_sha256: str
    inputs: dict[str, str]
    outputs: tuple[str, ...]
    seed: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)

    def to_json(self, table: str, columns: Mapping[str, Column]) -> str:
        block = asdict(self)
        block["outputs"] = list(self.outputs)
        block["table"] = table
        block["columns"] = {name: asdict(col) for name, col in columns.items()}
        return json.dumps(block, sort_keys=True)


@dataclass(frozen=True)
class Table:
    """A table to write: its rows, plus the unit and meaning of its columns."""

    frame: pd.DataFrame
    columns: Mapping[str, Column] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)


def artifact_path(stage_dir: str | Path, table: str) -> Path:
    return Path(stage_dir) / f"{table}{PARQUET_SUFFIX}"


def ensure_writable(folder: str | Path) -> Path:
    """Create ``folder`` (and parents) and prove a file can be created there, before any work starts."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-probe-{os.getpid()}-{secrets.token_hex(4)}"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise ArtifactError(
            f"{folder}: output folder is not writable ({exc.strerror or exc})",
            hint="set run_dir in the config to a folder you can write to",
        ) from exc
    return folder


def _to_arrow(frame: pd.DataFrame) -> pa.Table:
    bad = [c for c in frame.columns if not isinstance(c, str)]
    if bad:
        raise TypeError(f"artifact columns must be strings, got {bad[:3]}")
    return pa.Table.from_pandas(frame, preserve_index=False)


def _float_leaf(field: pa.Field) -> str | None:
    """Parquet path of a float column, or of the values of a list-of-float column (flattened images)."""
    if pa.types.is_floating(field.type):
        return field.name
    if pa.types.is_list(field.type) or pa.types.is_large_list(field.type) or pa.types.is_fixed_size_list(field.type):
        if pa.types.is_floating(field.type.value_type):
            return f"{field.name}.list.element"
    return None


def _write_parquet(table: pa.Table, path: Path) -> None:
    floats = [leaf for f in table.schema if (leaf := _float_leaf(f))]
    # Byte-stream-split and dictionary encoding exclude each other: floats get the first.
    dictionary = [f.name for f in table.schema if _float_leaf(f) is None and not pa.types.is_nested(f.type)]
    pq.write_table(
        table,
        path,
        compression="zstd",
        use_dictionary=dictionary or False,
        use_byte_stream_split=floats or False,
        write_statistics=True,
    )
    # Make the bytes durable before the rename publishes them.
    with open(path, "rb") as stream:
        os.fsync(stream.fileno())


def write_table_file(path: str | Path, name: str, table: Table, provenance: Provenance) -> Path:
    """Write one table with its provenance to ``path`` (durable on return). Called by the commit."""
    path = Path(path)
    arrow = _to_arrow(table.frame)
    unknown = set(table.columns) - set(arrow.column_names)
    if unknown:
        raise ValueError(f"table {name!r}: units given for missing columns {sorted(unknown)}")
    prov = provenance if not table.extra else _with_extra(provenance, table.extra)
    meta = dict(arrow.schema.metadata or {})
    meta[METADATA_KEY] = prov.to_json(name, table.columns).encode()
    _write_parquet(arrow.replace_schema_metadata(meta), path)
    return path


def _with_extra(provenance: Provenance, extra: Mapping[str, Any]) -> Provenance:
    merged = dict(provenance.extra)
    merged.update(extra)
    return replace(provenance, extra=merged)


@contextmanager
def _parquet_errors(path: Path) -> Iterator[None]:
    """Turn pyarrow's and the OS's read errors into one ArtifactError line naming the file."""
    try:
        yield
    except (pa.ArrowException, OSError) as exc:
        raise ArtifactError(f"{path}: not a readable Parquet artifact ({exc})") from exc


def announce_read(path: str | Path) -> None:
    """Raise the ``open`` audit event for a file that C code (Arrow, ezc3d, MuJoCo) is about to read, as Python's
    ``open`` would: the runner's check of undeclared reads sees it."""
    sys.audit("open", str(path), "rb", 0)


def read_table(path: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    """Read an artifact as a DataFrame (optionally only some columns)."""
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"{path}: artifact not found", hint="run the stage that writes it first")
    announce_read(path)
    with _parquet_errors(path):
        return pq.read_table(path, columns=columns).to_pandas()


def read_provenance(path: str | Path) -> dict[str, Any]:
    """The provenance block of an artifact (empty dict if the file carries none)."""
    path = Path(path)
    announce_read(path)
    with _parquet_errors(path):
        schema = pq.read_schema(path)
    raw = (schema.metadata or {}).get(METADATA_KEY)
    return json.loads(raw) if raw else {}


def describe(path: str | Path) -> dict[str, Any]:
    """Schema, row count and provenance of an artifact, for ``graspflow inspect``."""
    path = Path(path)
    with _parquet_errors(path):
        parquet = pq.ParquetFile(path)
    schema = parquet.schema_arrow
    return {
        "path": str(path),
        "rows": parquet.metadata.num_rows,
        "row_groups": parquet.metadata.num_row_groups,
        "size_bytes": path.stat().st_size,
        "columns": [(f.name, str(f.type)) for f in schema],
        "provenance": read_provenance(path),
    }
