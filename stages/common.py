"""What every stage command shares: the stage contract, the runner, progress and the error handler."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

import graspflow
from graspflow.config.loading import GraspflowConfig, load_config
from graspflow.errors import GraspflowError
from graspflow.io.artifacts import (
    Provenance,
    Table,
    artifact_path,
    ensure_writable,
    write_figure,
    write_tables,
    write_text,
)
from graspflow.io.hashing import sha256_file
from graspflow.pipeline.staleness import why_stale

EXIT_USER_ERROR = 2
console = Console(stderr=True, highlight=False, soft_wrap=True)


@dataclass(frozen=True)
class StageOutput:
    tables: dict[str, Table]
    summary: list[str] = field(default_factory=list)
    figures: dict[str, object] = field(default_factory=dict)  # file stem -> matplotlib figure
    files: dict[str, str] = field(default_factory=dict)  # path relative to the stage folder -> text


@dataclass(frozen=True)
class StageContext:
    config: GraspflowConfig
    stage_dir: Path
    quiet: bool

    def progress(self, description: str, total: int | None = None) -> Callable[[Iterator], Iterator]:
        """Wrap an iterator in a rich progress bar (silent with --quiet or when not on a terminal)."""
        quiet = self.quiet

        def wrap(items: Iterator) -> Iterator:
            if quiet:
                yield from items
                return
            columns = (
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
            )
            with Progress(*columns, console=console, transient=True) as bar:
                task = bar.add_task(description, total=total)
                for item in items:
                    yield item
                    bar.advance(task)

        return wrap


@dataclass(frozen=True)
class StageSpec:
    """A pipeline stage: its config section, code version, inputs and the function that runs it.

    ``code_version`` is bumped whenever the stage's output for the same inputs changes, so that
    ``graspflow run`` re-runs it (as DVC re-runs a stage whose command changed).
    """

    name: str
    code_version: str
    input_files: Callable[[GraspflowConfig], list[Path]]
    run: Callable[[StageContext], StageOutput]


def joint_angles_input(config: GraspflowConfig, source: str = "auto") -> Path:
    """The joint_angles a posture stage reads: fit's (mocap) or ingest's (glove data, robot logs);
    ``auto`` takes fit's when the config fits or a fit has been run."""
    fit = artifact_path(config.stage_dir("fit"), "joint_angles")
    if source == "fit" or (source == "auto" and (config.fit is not None or fit.is_file())):
        return fit
    return artifact_path(config.stage_dir("ingest"), "joint_angles")


def execute(spec: StageSpec, config: GraspflowConfig, *, force: bool, quiet: bool) -> tuple[bool, str]:
    """Run one stage unless it is up to date. Returns (ran, reason)."""
    stage_dir = config.stage_dir(spec.name)
    config_sha = config.section_sha256(spec.name)
    inputs = spec.input_files(config)
    reason = (
        "forced"
        if force
        else why_stale(stage_dir, code_version=spec.code_version, config_sha256=config_sha, input_files=inputs)
    )
    if reason is None:
        return False, "up to date"
    ensure_writable(stage_dir)
    output = spec.run(StageContext(config, stage_dir, quiet))
    provenance = Provenance(
        stage=spec.name,
        graspflow_version=graspflow.__version__,
        code_version=spec.code_version,
        config_sha256=config_sha,
        inputs={str(p): sha256_file(p) for p in inputs},
        outputs=tuple(output.tables),
        seed=config.seed,
    )
    written = write_tables(stage_dir, output.tables, provenance)
    for stem, figure in output.figures.items():
        write_figure(figure, stage_dir / "figures" / f"{stem}.png")
    for relative, text in output.files.items():
        write_text(stage_dir / relative, text)
    if not quiet:
        for line in output.summary:
            console.print(f"  {line}")
        for name, path in written.items():
            console.print(f"  wrote {path} ({len(output.tables[name].frame)} rows)")
    return True, reason


def user_errors(command: Callable) -> Callable:
    """Print a GraspflowError as one line and exit 2; anything else keeps its traceback."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except GraspflowError as exc:
            console.print(f"error: {exc.one_line()}", markup=False)
            raise typer.Exit(EXIT_USER_ERROR) from None
        except KeyboardInterrupt:
            console.print("interrupted: no artifact of the running stage was replaced", markup=False)
            sys.exit(130)

    return wrapper


def load(config_path: Path) -> GraspflowConfig:
    return load_config(config_path)


def single_stage_app(spec: StageSpec, help_text: str) -> typer.Typer:
    """The ``grasp-<stage> CONFIG`` command for one stage."""
    app = typer.Typer(add_completion=False, help=help_text, rich_markup_mode=None)

    @app.command(help=help_text)
    @user_errors
    def command(
        config: Annotated[Path, typer.Argument(help="YAML config file; the stage reads its own section.")],
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars or summaries.")] = False,
        if_stale: Annotated[
            bool,
            typer.Option(
                "--if-stale", help="Skip the stage when its artifacts are up to date (as graspflow run does)."
            ),
        ] = False,
    ) -> None:
        cfg = load(config)
        if getattr(cfg, spec.name) is None:
            raise GraspflowError(f"{config}: no '{spec.name}:' section, nothing for grasp-{spec.name} to do")
        ran, reason = execute(spec, cfg, force=not if_stale, quiet=quiet)
        if not quiet:
            console.print(f"{spec.name}: {'ran' if ran else 'up to date'}" + (f" ({reason})" if ran else ""))

    return app


def not_built_app(stage: str, issue: str) -> typer.Typer:
    """A placeholder command for a stage of the design that this version does not implement yet."""
    app = typer.Typer(add_completion=False, rich_markup_mode=None)

    @app.command(help=f"The {stage} stage. Not built yet in this version (see the issue '{issue}').")
    @user_errors
    def command(config: Annotated[Path, typer.Argument(help="YAML config file.")]) -> None:
        from graspflow.errors import StageNotBuiltError

        raise StageNotBuiltError(
            f"grasp-{stage}: the {stage} stage is not built yet in graspflow {graspflow.__version__} (planned: {issue})"
        )

    return app
