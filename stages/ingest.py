"""grasp-ingest: recordings in their real formats -> markers / keypoints / joint_angles / tactile / trials."""

from __future__ import annotations

from graspflow.ingest.build import INGEST_TABLES, ingest, source_files
from graspflow.ingest.config import IngestConfig
from graspflow.pipeline.contract import FileInput, Outputs, Stage, StageContext, StageResult


def reads(config) -> list[FileInput]:
    return [FileInput(path) for path in source_files(config.ingest)]


def run(ctx: StageContext) -> StageResult:
    section = ctx.section
    result = ingest(section, progress=ctx.progress("ingest sources", total=len(section.sources)))
    return StageResult(result.tables, result.summary)


STAGE = Stage(
    name="ingest",
    code_version="2",
    section=IngestConfig,
    reads=reads,
    writes=Outputs(tables=INGEST_TABLES),
    run=run,
    help=(
        "Read the recordings listed under 'ingest: sources:' (kinds c3d, qualisys_tsv, csv_markers, contactpose, "
        "joint_angles, icub_grasp), validate them, cut them into trials and write <run_dir>/ingest/*.parquet."
    ),
)
