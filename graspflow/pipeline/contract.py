"""The stage contract: what a stage reads, what it writes, and the one result type every stage returns.

A stage is data (:class:`Stage`): the runner orders stages by the inputs they declare, checks those
inputs before anything runs, hashes them, runs the stage into a staging folder and commits its
outputs at once. Adding a stage is one module that builds a ``Stage`` plus one line in the registry.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from graspflow.errors import ArtifactError
from graspflow.io.artifacts import Table, artifact_path, read_table
from graspflow.io.commit import Staging


@dataclass(frozen=True)
class TableInput:
    """A table that another stage writes (``<its folder>/<table>.parquet``)."""

    stage: str
    table: str
    required: bool = True


@dataclass(frozen=True)
class FileInput:
    """A file from outside the artifact store: a recording, a segmentation table, a lab data set."""

    path: Path
    required: bool = True


@dataclass(frozen=True)
class StageFileInput:
    """A file or folder (hashed as a whole) in another stage's output folder: the fit's calibrated hand models
    (``models``), a stage's commit record (what it wrote, with sha256 and wall time)."""

    stage: str
    relative: str
    required: bool = True


Input = TableInput | FileInput | StageFileInput


@dataclass(frozen=True)
class Outputs:
    """What a stage may write besides its figures: table names and file patterns."""

    tables: tuple[str, ...]
    files: tuple[str, ...] = ()  # glob patterns relative to the stage folder, e.g. "models/*.xml"

    def undeclared(self, tables: Sequence[str], files: Sequence[str], figure_stems: Sequence[str]) -> list[str]:
        """Outputs of a run that the declaration does not name (a bug in the stage)."""
        figures = {f"figures/{stem}.png" for stem in figure_stems}
        wrong = [f"table {t}" for t in tables if t not in self.tables]
        wrong += [f"file {f}" for f in files if f not in figures and not any(fnmatch.fnmatch(f, p) for p in self.files)]
        return wrong


@dataclass
class StageResult:
    """What a stage's run returns: the tables to commit (the stage's figures are drawn from them) and a summary.

    Every other file a stage writes (models, renders, the lab's recordings, the report's pages) goes to
    ``StageContext.output_path`` and is committed with the tables.
    """

    tables: dict[str, Table]
    summary: list[str] = field(default_factory=list)


FigureFunction = Callable[[Mapping[str, pd.DataFrame]], Any]


@dataclass(frozen=True)
class Stage:
    """A pipeline stage.

    ``reads`` gives the inputs for a loaded config; ``figures`` maps each figure stem (written as
    ``figures/<stem>.png``) to a function that draws it from the stage's own output tables, so that
    the report can redraw it from the artifacts.
    ``code_version`` is bumped whenever the stage's output for the same inputs changes, so that
    ``graspflow run`` re-runs it (as DVC re-runs a stage whose command changed). ``folder`` places the
    outputs of a configured stage somewhere other than ``<run_dir>/<name>`` (the lab writes the
    recordings it generates into its ``out_dir``).
    """

    name: str
    code_version: str
    section: type
    reads: Callable[[Any], Sequence[Input]]
    writes: Outputs
    run: Callable[[StageContext], StageResult]
    figures: Mapping[str, FigureFunction] = field(default_factory=dict)
    folder: Callable[[Any], Path] | None = None
    help: str = ""

    def output_dir(self, config) -> Path:
        """Where the stage's outputs are; ``<run_dir>/<name>`` when it has no folder of its own or no section."""
        if self.folder is None or getattr(config, self.name, None) is None:
            return config.run_dir / self.name
        return self.folder(config)


def drawn_from(*names: str) -> Callable[[Callable], FigureFunction]:
    """Make ``draw(table_a, table_b, ...)`` a figure function that draws only when those tables were written."""

    def wrap(draw: Callable) -> FigureFunction:
        return lambda tables: draw(*(tables[n] for n in names)) if all(n in tables for n in names) else None

    return wrap


def draw_figures(stage: Stage, tables: Mapping[str, pd.DataFrame]) -> Iterator[tuple[str, Any]]:
    """The stage's figures whose tables exist, drawn from those tables (stem, matplotlib figure)."""
    for stem, function in stage.figures.items():
        figure = function(tables)
        if figure is not None:
            yield stem, figure


@dataclass(frozen=True)
class StageContext:
    """What a running stage sees: its config, where its inputs are, and where to put its files."""

    config: Any
    stage: Stage
    folders: Mapping[str, Path]  # every registered stage -> its output folder
    staging: Staging
    progress: Callable[[str, int | None], Callable[[Iterator], Iterator]]
    declared: Mapping[str, tuple[str, ...]] = field(default_factory=dict)  # every stage -> the tables it writes
    configured: tuple[str, ...] = ()  # the config's stages, in the order the runner runs them

    @property
    def section(self):
        return getattr(self.config, self.stage.name)

    def input_path(self, item: Input) -> Path:
        return resolve_input(item, self.folders)

    def has(self, stage: str, table: str) -> bool:
        return self.input_path(TableInput(stage, table)).is_file()

    def read(self, stage: str, table: str) -> pd.DataFrame:
        """An upstream table the stage declared; ArtifactError names the stage to run when it is absent."""
        path = self.input_path(TableInput(stage, table))
        if not path.is_file():
            raise ArtifactError(f"{path}: not found", hint=f"run the {stage} stage first")
        return read_table(path)

    def output_path(self, relative: str | Path) -> Path:
        """Where the stage writes a file of its own (committed with its tables)."""
        return self.staging.path(relative)


def resolve_input(item: Input, folders: Mapping[str, Path]) -> Path:
    if isinstance(item, FileInput):
        return Path(item.path)
    if isinstance(item, StageFileInput):
        return folders[item.stage] / item.relative
    return artifact_path(folders[item.stage], item.table)
