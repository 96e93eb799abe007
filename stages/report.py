"""graspflow report: the papers' experiments from the run's artifacts, as one self-contained HTML page."""

from __future__ import annotations

import yaml

from graspflow.io.commit import COMMIT_RECORD
from graspflow.pipeline.contract import (
    FileInput,
    Input,
    Outputs,
    Stage,
    StageContext,
    StageFileInput,
    StageResult,
    TableInput,
)
from graspflow.report.build import REAL_TABLES, SECTION_TABLES, build_report, report_pages
from graspflow.report.config import ReportConfig
from graspflow.report.model import Report
from graspflow.report.values import load_paper_values


def reads(config) -> list[Input]:
    """Every table the chosen sections show and each stage's commit record (figures and wall times), all
    optional: a section whose artifacts are absent says which stage to run."""
    cfg: ReportConfig = config.report
    items: list[Input] = []
    for section in cfg.sections:
        for stage, tables in SECTION_TABLES.get(section, {}).items():
            items += [TableInput(stage, table, required=False) for table in tables]
            items.append(StageFileInput(stage, COMMIT_RECORD, required=False))
    # The environment table shows every configured stage's wall time and versions.
    items += [StageFileInput(name, COMMIT_RECORD, required=False) for name in config.sections() if name != "report"]
    if "real" in cfg.sections and cfg.real_recordings is not None:
        for stage, tables in REAL_TABLES.items():
            folder = cfg.real_recordings / stage
            items += [FileInput(folder / f"{table}.parquet", required=False) for table in tables]
            items.append(FileInput(folder / COMMIT_RECORD, required=False))
    return list(dict.fromkeys(items))


def build(ctx: StageContext) -> Report:
    """The report of the run, from the artifacts of the stages before it."""
    config, cfg = ctx.config, ctx.section
    paper = load_paper_values(cfg.paper_values, ctx.declared)
    configured = [name for name in ctx.configured if name != "report"]
    sections = {
        name: yaml.safe_dump(getattr(config, name).model_dump(mode="json"), sort_keys=False) for name in configured
    }
    real = cfg.real_recordings if "real" in cfg.sections else None
    return build_report(
        title=cfg.title,
        sections=cfg.sections,
        folders={name: ctx.folders[name] for name in configured},
        run_dir=config.run_dir,
        paper=paper,
        config=sections,
        stages=configured,
        real_folders={stage: real / stage for stage in REAL_TABLES} if real is not None else None,
        real_dir=real,
    )


def run(ctx: StageContext) -> StageResult:
    report = build(ctx)
    summary = [f"{len(report.sections)} sections: {', '.join(s.id for s in report.sections)}"]
    summary += [f"{s.id}: {line}" for s in report.sections for line in s.missing]
    for relative, text in report_pages(report).items():
        ctx.output_path(relative).write_text(text)
    return StageResult({}, summary)


STAGE = Stage(
    name="report",
    code_version="3",
    section=ReportConfig,
    reads=reads,
    writes=Outputs(tables=(), files=("index.html", "summary.md")),
    run=run,
    folder=lambda config: config.run_dir / "reports",
    help=(
        "Write the report: one section per paper (eigenspaces, contactpose, kinaesthetic, multimodal), the robot "
        "hands and the real recordings, each with the paper's numbers beside graspflow's, the config, the "
        "artifacts' sha256 and the figures. Reads the configured stages' artifacts; writes "
        "<run_dir>/reports/index.html (self-contained) and summary.md."
    ),
)
