"""Read a run's artifacts for the report: tables, figures and commit records, each read once."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.io.artifacts import PARQUET_SUFFIX, read_table
from graspflow.io.commit import read_commit
from graspflow.report.model import ArtifactRow, Figure
from graspflow.report.values import Ref


class RunArtifacts:
    """The outputs of one run: ``folders`` maps each stage to its output folder, ``root`` is the run folder
    that printed paths are relative to."""

    def __init__(self, folders: Mapping[str, Path], root: Path):
        self.folders = {name: Path(folder) for name, folder in folders.items()}
        self.root = Path(root)
        self.record = cache(self._record)
        self.table = cache(self._table)
        self._text: dict[tuple[str, str, str], np.ndarray] = {}

    def _record(self, stage: str) -> dict | None:
        folder = self.folders.get(stage)
        return read_commit(folder) if folder is not None else None

    def _table(self, stage: str, table: str) -> pd.DataFrame | None:
        """The table, or None when its stage did not write it (or was not run)."""
        record = self.record(stage)
        if record is None or table not in record.get("tables", ()):
            return None
        path = self.folders[stage] / f"{table}{PARQUET_SUFFIX}"
        return read_table(path) if path.is_file() else None

    def has(self, stage: str, *tables: str) -> bool:
        return all(self.table(stage, table) is not None for table in tables)

    def missing(self, stage: str, *tables: str) -> list[str]:
        """One line per absent table, naming the stage that writes it."""
        return [
            f"{self.display(stage, table + PARQUET_SUFFIX)} is missing: run the {stage} stage "
            f"(graspflow run CONFIG --until {stage})"
            for table in tables
            if self.table(stage, table) is None
        ]

    def value(self, ref: Ref) -> float:
        frame = self.table(ref.stage, ref.table)
        if frame is None:
            return float("nan")

        def text(column: str) -> np.ndarray:  # a column as text, converted once per report
            key = (ref.stage, ref.table, column)
            if key not in self._text:
                self._text[key] = frame[column].astype(str).to_numpy()
            return self._text[key]

        return ref.evaluate(frame, text)

    def display(self, stage: str, relative: str) -> str:
        path = self.folders[stage] / relative
        try:
            return str(path.relative_to(self.root))
        except ValueError:
            return str(path)

    def artifact(self, stage: str, relative: str) -> ArtifactRow | None:
        """The committed sha256 and stage facts of one output (``synergies.parquet``, ``figures/x.png``)."""
        record = self.record(stage)
        if record is None or relative not in record.get("outputs", {}):
            return None
        return ArtifactRow(
            path=self.display(stage, relative),
            sha256=record["outputs"][relative],
            stage=stage,
            code_version=str(record.get("code_version", "")),
            wall_s=record.get("wall_s"),
        )

    def tables_used(self, stage: str, *tables: str) -> list[ArtifactRow]:
        rows = (self.artifact(stage, f"{table}{PARQUET_SUFFIX}") for table in tables)
        return [row for row in rows if row is not None]

    def figure(self, stage: str, relative: str, caption: str) -> Figure | None:
        """A committed PNG of the stage, when the stage wrote it."""
        row = self.artifact(stage, relative)
        path = self.folders[stage] / relative
        if row is None or not path.is_file():
            return None
        return Figure(caption=caption, png=path.read_bytes(), source=row.path, sha256=row.sha256)

    def figures(self, stage: str, captions: Mapping[str, str]) -> list[Figure]:
        found = (self.figure(stage, relative, caption) for relative, caption in captions.items())
        return [figure for figure in found if figure is not None]
