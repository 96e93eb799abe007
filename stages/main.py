"""graspflow: run the pipeline, inspect artifacts."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table as RichTable

from graspflow.errors import GraspflowError
from graspflow.io.artifacts import describe
from graspflow.report.config import ReportConfig
from stages.commands import run_stage
from stages.common import console, progress_bars, reporter, user_errors
from stages.registry import PIPELINE, PLANNED, load

app = typer.Typer(
    add_completion=False,
    rich_markup_mode=None,
    help="graspflow: recordings of grasping -> joint angles -> synergies -> taxonomy -> robot grasps.",
    no_args_is_help=True,
)


def _check_stage_name(name: str | None, option: str) -> None:
    if name is None or name in PIPELINE.stages:
        return
    if name in PLANNED:
        raise GraspflowError(f"{option} {name}: the {name} stage is not built yet in this version")
    known = ", ".join([*PIPELINE.names, *PLANNED])
    raise GraspflowError(f"{option} {name}: unknown stage (stages: {known})")


def _run(cfg, plan: list[str], *, force: bool, quiet: bool) -> list:
    return PIPELINE.run(
        cfg, plan, force=force, progress=progress_bars(quiet), report=reporter(quiet, PIPELINE.folders(cfg))
    )


@app.command()
@user_errors
def run(
    config: Annotated[Path, typer.Argument(help="YAML config; each section present runs its stage.")],
    force: Annotated[bool, typer.Option("--force", help="Run every selected stage even if it is up to date.")] = False,
    only: Annotated[str | None, typer.Option("--only", help="Run just this stage.")] = None,
    until: Annotated[
        str | None, typer.Option("--until", help="Run this stage and every configured stage it reads from.")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars or summaries.")] = False,
) -> None:
    """Run the configured stages in the order their inputs require, skipping those that are up to date."""
    _check_stage_name(only, "--only")
    _check_stage_name(until, "--until")
    if only and until:
        raise GraspflowError("--only and --until exclude each other")
    cfg = load(config)
    if only:
        plan = [only] if getattr(cfg, only) is not None else []
    elif until:
        plan = PIPELINE.upstream_of(until, cfg) if getattr(cfg, until) is not None else []
    else:
        plan = PIPELINE.order(cfg)
    if not plan:
        raise GraspflowError(f"{config}: no stage to run (no section for {only or until or 'any stage'})")
    executions = _run(cfg, plan, force=force, quiet=quiet)
    if not any(e.ran for e in executions):
        console.print("nothing to do: every stage is up to date")


@app.command()
@user_errors
def report(
    config: Annotated[Path, typer.Argument(help="YAML config of the run to report on.")],
    force: Annotated[bool, typer.Option("--force", help="Rewrite the report even if it is up to date.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No summary lines.")] = False,
) -> None:
    """Write <run_dir>/reports/index.html and summary.md from the artifacts that exist; runs no other stage (the
    report's defaults where the config has no section of its own)."""
    run_stage(config, "report", force=force, quiet=quiet, default_section=True)
    if not quiet:
        cfg = load(config)
        folder = PIPELINE.stages["report"].output_dir(cfg.model_copy(update={"report": cfg.report or ReportConfig()}))
        console.print(f"report: {folder / 'index.html'}", markup=False)


@app.command()
@user_errors
def lab(
    config: Annotated[Path, typer.Argument(help="YAML config with a 'lab:' section.")],
    force: Annotated[bool, typer.Option("--force", help="Regenerate even if the data matches the config.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines.")] = False,
) -> None:
    """Generate the virtual lab's recordings (C3D, ContactPose JSON, iCub text, ...) with ground truth."""
    run_stage(config, "lab", force=force, quiet=quiet)


@app.command()
@user_errors
def inspect(
    artifact: Annotated[Path, typer.Argument(help="A graspflow Parquet artifact.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print everything as one JSON document.")] = False,
) -> None:
    """Print an artifact's schema, row count and provenance block."""
    info = describe(artifact)
    if as_json:
        typer.echo(json.dumps(info, indent=2, default=str))
        return
    out = typer.echo
    out(f"{info['path']}: {info['rows']} rows, {len(info['columns'])} columns, {info['size_bytes']} bytes")
    prov = info["provenance"]
    units = prov.get("columns", {})
    table = RichTable("column", "type", "unit", "meaning", box=None)
    for name, kind in info["columns"]:
        col = units.get(name, {})
        table.add_row(name, kind, col.get("unit", ""), col.get("meaning", ""))
    from rich.console import Console

    Console(highlight=False, soft_wrap=False, width=140).print(table)
    if not prov:
        out("provenance: none (not written by graspflow)")
        return
    out("provenance:")
    for key in ("stage", "table", "graspflow_version", "code_version", "config_sha256", "seed", "outputs"):
        out(f"  {key}: {prov.get(key)}")
    out("  inputs:")
    for name, digest in sorted(prov.get("inputs", {}).items()):
        out(f"    {digest[:16]}  {name}")
    extra = dict(prov.get("extra") or {})
    joints = extra.pop("joints", None)
    if joints is not None:
        out(f"  joint set ({len(joints)}): {', '.join(joints)}")
    for source, names in (extra.pop("joint_sets", None) or {}).items():
        out(f"  joint set of {source} ({len(names)}): {', '.join(names)}")
    if extra:
        out(f"  extra: {json.dumps(extra, default=str)}")


def main() -> None:
    app()
