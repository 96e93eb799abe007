"""The one-stage commands (``grasp-lab``, ``grasp-ingest``, ..., ``grasp-report``): each runs its stage of a config."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from graspflow.errors import GraspflowError
from stages.common import progress_bars, reporter, user_errors
from stages.registry import PIPELINE, load


def run_stage(config: Path, name: str, *, force: bool, quiet: bool, default_section: bool = False) -> None:
    """Run one stage of ``config``; with ``default_section`` its defaults stand in for a missing section."""
    cfg = load(config)
    if getattr(cfg, name) is None:
        if not default_section:
            raise GraspflowError(f"{config}: no '{name}:' section, nothing for grasp-{name} to do")
        cfg = cfg.model_copy(update={name: PIPELINE.stages[name].section()})
    PIPELINE.run(cfg, [name], force=force, progress=progress_bars(quiet), report=reporter(quiet, PIPELINE.folders(cfg)))


def stage_app(name: str, *, default_section: bool = False) -> typer.Typer:
    """The ``grasp-<name> CONFIG`` command."""
    stage = PIPELINE.stages[name]
    app = typer.Typer(add_completion=False, help=stage.help, rich_markup_mode=None)

    @app.command(help=stage.help)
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
        run_stage(config, name, force=not if_stale, quiet=quiet, default_section=default_section)

    return app


def lab() -> None:
    stage_app("lab")()


def ingest() -> None:
    stage_app("ingest")()


def fit() -> None:
    stage_app("fit")()


def decompose() -> None:
    stage_app("decompose")()


def taxonomy() -> None:
    stage_app("taxonomy")()


def map() -> None:
    stage_app("map")()


def simulate() -> None:
    stage_app("simulate")()


def report() -> None:
    stage_app("report", default_section=True)()
