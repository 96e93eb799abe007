"""graspflow: run the pipeline, inspect artifacts."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table as RichTable

from graspflow.errors import GraspflowError
from graspflow.io.artifacts import describe
from stages.common import console, execute, load, user_errors
from stages.lab import ensure_lab_before_loading, run_lab
from stages.registry import BUILT, ORDER

app = typer.Typer(
    add_completion=False,
    rich_markup_mode=None,
    help="graspflow: recordings of grasping -> joint angles -> synergies -> taxonomy -> robot grasps.",
    no_args_is_help=True,
)


def _check_stage_name(name: str | None, option: str) -> None:
    if name is None:
        return
    if name not in ORDER:
        raise GraspflowError(f"{option} {name}: unknown stage (stages: {', '.join(ORDER)})")
    if name not in BUILT:
        raise GraspflowError(f"{option} {name}: the {name} stage is not built yet in this version")


@app.command()
@user_errors
def run(
    config: Annotated[Path, typer.Argument(help="YAML config; each section present runs its stage.")],
    force: Annotated[bool, typer.Option("--force", help="Run every selected stage even if it is up to date.")] = False,
    only: Annotated[str | None, typer.Option("--only", help="Run just this stage.")] = None,
    until: Annotated[str | None, typer.Option("--until", help="Run the stages up to and including this one.")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars or summaries.")] = False,
) -> None:
    """Run the configured stages in order, skipping those whose config section and inputs are unchanged."""
    _check_stage_name(only, "--only")
    _check_stage_name(until, "--until")
    if only and until:
        raise GraspflowError("--only and --until exclude each other")
    lab = ensure_lab_before_loading(config, force=False, quiet=quiet)
    if lab is not None:
        console.print(f"lab: generated ({lab[1]})" if lab[0] else "lab: up to date")
    cfg = load(config)
    selected = [s for s in ORDER if s in BUILT and getattr(cfg, s, None) is not None]
    if only:
        selected = [s for s in selected if s == only]
    if until:
        selected = [s for s in selected if ORDER.index(s) <= ORDER.index(until)]
    if not selected and lab is not None and not (only or until):
        return
    if not selected:
        raise GraspflowError(f"{config}: no stage to run (no section for {only or until or 'any stage'})")
    ran_any = False
    for index, name in enumerate(selected):
        try:
            ran, reason = execute(BUILT[name], cfg, force=force, quiet=quiet)
        except GraspflowError as exc:
            skipped = selected[index + 1 :]
            if skipped:
                exc.message += f" [stage {name} failed; not run: {', '.join(skipped)}]"
            raise
        ran_any |= ran
        console.print(f"{name}: ran ({reason})" if ran else f"{name}: up to date")
    if not ran_any and not (lab and lab[0]):
        console.print("nothing to do: every stage is up to date")


@app.command()
@user_errors
def lab(
    config: Annotated[Path, typer.Argument(help="YAML config with a 'lab:' section.")],
    force: Annotated[bool, typer.Option("--force", help="Regenerate even if the data matches the config.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines.")] = False,
) -> None:
    """Generate the virtual lab's recordings (C3D, ContactPose JSON, iCub text, ...) with ground truth."""
    ran, reason = run_lab(load(config), force=force, quiet=quiet)
    console.print(f"lab: generated ({reason})" if ran else "lab: up to date")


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
    if prov.get("extra"):
        out(f"  extra: {json.dumps(prov['extra'], default=str)}")


def main() -> None:
    app()
