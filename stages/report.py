"""graspflow report: the papers' experiments from the run's artifacts, as one self-contained HTML page."""

from __future__ import annotations

import yaml

from graspflow.io.commit import COMMIT_RECORD
from graspflow.pipeline.contract import FileInput, Input, Outputs, Stage, StageContext, StageResult, TableInput
from graspflow.report.build import REAL_TABLES, SECTION_TABLES, build_report, write_report
from graspflow.report.config import ReportConfig
from graspflow.report.model import Report
from graspflow.report.values import load_paper_values


def _stage_folders(config) -> dict:
    from stages.registry import PIPELINE  # the registry imports this module

    return PIPELINE.folders(config)


def reads(config) -> list[Input]:
    """Every table the chosen sections show and each stage's commit record (figures and wall times), all
    optional: a section whose artifacts are absent says which stage to run."""
    cfg: ReportConfig = config.report
    folders = _stage_folders(config)
    items: list[Input] = []
    for section in cfg.sections:
        for stage, tables in SECTION_TABLES.get(section, {}).items():
            items += [TableInput(stage, table, required=False) for table in tables]
            items.append(FileInput(folders[stage] / COMMIT_RECORD, required=False))
    if "real" in cfg.sections and cfg.real_recordings is not None:
        for stage, tables in REAL_TABLES.items():
            folder = cfg.real_recordings / stage
            items += [FileInput(folder / f"{table}.parquet", required=False) for table in tables]
            items.append(FileInput(folder / COMMIT_RECORD, required=False))
    return list(dict.fromkeys(items))


def build(config, folders) -> Report:
    """The report of ``config``'s run, from the artifacts in ``folders`` (stage -> output folder)."""
    from stages.registry import PIPELINE

    cfg: ReportConfig = config.report
    declared = {name: stage.writes.tables for name, stage in PIPELINE.stages.items()}
    paper = load_paper_values(cfg.paper_values, declared)
    configured = [name for name in PIPELINE.order(config) if name != "report"]
    sections = {
        name: yaml.safe_dump(getattr(config, name).model_dump(mode="json"), sort_keys=False) for name in configured
    }
    real = cfg.real_recordings if "real" in cfg.sections else None
    return build_report(
        title=cfg.title,
        sections=cfg.sections,
        folders={name: folders[name] for name in configured},
        run_dir=config.run_dir,
        paper=paper,
        config=sections,
        stages=configured,
        real_folders={stage: real / stage for stage in REAL_TABLES} if real is not None else None,
        real_dir=real,
    )


def run(ctx: StageContext) -> StageResult:
    report = build(ctx.config, ctx.folders)
    summary = [f"{len(report.sections)} sections: {', '.join(s.id for s in report.sections)}"]
    summary += [f"{s.id}: {line}" for s in report.sections for line in s.missing]
    return StageResult({}, summary, files=write_report(report))


STAGE = Stage(
    name="report",
    code_version="3",
    section=ReportConfig,
    reads=reads,
    writes=Outputs(tables=(), files=("index.html", "summary.md")),
    run=run,
    folder=lambda config: config.run_dir / "reports",
    help=(
        "Write the report: one section per paper (the eigenspaces paper Multiple Eigenspaces, 001 ContactPose, 002 "
        "Kinaesthetic, 003 Multimodal), the robot hands and the real recordings, each with the paper's numbers "
        "beside graspflow's, the config, the artifacts' sha256 and the figures. Reads the configured stages' "
        "artifacts; writes <run_dir>/reports/index.html (self-contained) and summary.md."
    ),
)
