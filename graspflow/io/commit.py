"""One atomic commit for everything a stage writes: tables, figures and any other file.

A stage writes into a :class:`Staging` folder inside its own output folder. When the stage is done,
:func:`commit` hashes every staged file, writes the tables (their provenance lists those hashes),
writes the commit record and only then renames everything into place, so a failing or killed stage
leaves the previous outputs byte-identical. Outputs of the previous commit that this one no longer
produces are removed, so a folder always holds one consistent set.

The commit record ``graspflow-commit.json`` is the stage's index, as ``dvc.lock`` is DVC's: code
version, config hash, the sha256 of every input and of every output, and the stage's summary lines.
Staleness reads it first.
"""

from __future__ import annotations

import io
import json
import os
import secrets
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from graspflow.errors import ArtifactError
from graspflow.io.artifacts import PARQUET_SUFFIX, Provenance, Table, artifact_path, ensure_writable, write_table_file
from graspflow.io.hashing import sha256_file

COMMIT_RECORD = "graspflow-commit.json"
_STAGING_PREFIX = ".staging-"


class Staging:
    """A private folder inside ``folder`` where one stage run writes its outputs before the commit."""

    def __init__(self, folder: str | Path):
        self.created = not Path(folder).exists()  # a failed first run leaves no empty stage folder behind
        self.folder = ensure_writable(folder)
        for leftover in self.folder.glob(f"{_STAGING_PREFIX}*"):
            # The caller holds the folder's lock, so any staging folder left here is from a killed run.
            shutil.rmtree(leftover, ignore_errors=True)
        self.root = self.folder / f"{_STAGING_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        self.root.mkdir()

    def path(self, relative: str | Path) -> Path:
        """Where to write the output ``relative`` (to the stage folder); its parent folders exist."""
        relative = Path(relative)
        if relative.is_absolute() or ".." in relative.parts or relative.name == COMMIT_RECORD:
            raise ValueError(f"output paths are relative to the stage folder, got {relative}")
        target = self.root / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        return target

    def write_figure(self, relative: str | Path, figure, dpi: int = 110) -> Path:
        """Render a matplotlib figure to PNG and close it."""
        import matplotlib.pyplot as plt

        buffer = io.BytesIO()
        try:
            figure.savefig(buffer, dpi=dpi, format="png")
        finally:
            plt.close(figure)
        target = self.path(relative)
        target.write_bytes(buffer.getvalue())
        return target

    def files(self) -> list[str]:
        """Relative paths of everything staged so far, sorted."""
        return sorted(str(p.relative_to(self.root)) for p in self.root.rglob("*") if p.is_file())

    def discard(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)
        if self.created and not any(self.folder.iterdir()):
            self.folder.rmdir()


def read_commit(folder: str | Path) -> dict[str, Any] | None:
    """The commit record of a stage folder, ``None`` if there is none; unreadable raises ArtifactError."""
    path = Path(folder) / COMMIT_RECORD
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ArtifactError(f"{path}: unreadable commit record ({exc})") from exc


def commit(
    staging: Staging,
    tables: Mapping[str, Table],
    provenance: Provenance,
    summary: Sequence[str] = (),
    wall_s: float | None = None,
) -> dict[str, Any]:
    """Publish ``tables`` and every file in ``staging`` at once; returns the commit record.

    ``provenance.outputs`` must name the tables; its ``files`` are filled in here with the sha256 of
    every staged file, so each table records the figures and files written with it. ``summary`` (the
    stage's lines for a person) is kept in the record, with ``wall_s``, the seconds the stage took.
    """
    if set(provenance.outputs) != set(tables):
        raise ValueError(f"provenance lists {sorted(provenance.outputs)} but tables are {sorted(tables)}")
    folder = staging.folder
    try:
        files = {name: sha256_file(staging.root / name) for name in staging.files()}
        clash = sorted(set(files) & {f"{t}{PARQUET_SUFFIX}" for t in tables})
        if clash:
            raise ValueError(f"{clash[0]} was staged as a file and given as a table")
        provenance = replace(provenance, files=files)
        outputs = dict(files)
        for name, table in tables.items():
            relative = f"{name}{PARQUET_SUFFIX}"
            write_table_file(staging.path(relative), name, table, provenance)
            outputs[relative] = sha256_file(staging.root / relative)
        record = {
            **asdict(provenance),
            "outputs": dict(sorted(outputs.items())),
            "tables": sorted(tables),
            "summary": list(summary),
            "wall_s": wall_s,
        }
        record.pop("files")
        staged_record = staging.root / COMMIT_RECORD
        staged_record.write_text(json.dumps(record, indent=1, sort_keys=True))
        _fsync(staged_record)
    except OSError as exc:
        staging.discard()
        raise ArtifactError(f"{folder}: cannot write outputs ({exc.strerror or exc})") from exc
    except BaseException:
        staging.discard()
        raise
    previous = _previous_outputs(folder)
    for relative in outputs:
        final = folder / relative
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging.root / relative, final)
    os.replace(staged_record, folder / COMMIT_RECORD)
    staging.discard()
    _prune(folder, previous - set(outputs), tables)
    return record


def _fsync(path: Path) -> None:
    with open(path, "rb") as stream:
        os.fsync(stream.fileno())


def _previous_outputs(folder: Path) -> set[str]:
    try:
        record = read_commit(folder)
    except ArtifactError:
        return set()
    return set((record or {}).get("outputs", {}))


def _prune(folder: Path, stale: set[str], tables: Mapping[str, Table]) -> None:
    """Remove the previous commit's outputs that this one does not produce, and stray top-level tables."""
    stale |= {p.name for p in folder.glob(f"*{PARQUET_SUFFIX}") if p.stem not in tables}
    for relative in sorted(stale):
        path = folder / relative
        path.unlink(missing_ok=True)
        parent = path.parent
        while parent != folder and parent.is_dir() and not any(parent.iterdir()):
            parent.rmdir()
            parent = parent.parent


def write_tables(stage_dir: str | Path, tables: Mapping[str, Table], provenance: Provenance) -> dict[str, Path]:
    """Commit ``tables`` alone into ``stage_dir``, all or nothing."""
    commit(Staging(stage_dir), tables, provenance)
    return {name: artifact_path(stage_dir, name) for name in tables}
