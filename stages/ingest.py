"""grasp-ingest: recordings in their real formats -> markers / keypoints / joint_angles / tactile / trials."""

from __future__ import annotations

from graspflow.ingest.build import ingest, ingest_input_files
from stages.common import StageContext, StageOutput, StageSpec, single_stage_app


def run(ctx: StageContext) -> StageOutput:
    section = ctx.config.ingest
    result = ingest(section, progress=ctx.progress("ingest sources", total=len(section.sources)))
    return StageOutput(result.tables, result.summary)


STAGE = StageSpec(
    name="ingest",
    code_version="1",
    input_files=lambda config: ingest_input_files(config.ingest),
    run=run,
)

HELP = (
    "Read the recordings listed under 'ingest: sources:' (kinds c3d, qualisys_tsv, csv_markers, contactpose, "
    "joint_angles, icub_grasp), validate them, cut them into trials and write <run_dir>/ingest/*.parquet."
)
app = single_stage_app(STAGE, HELP)


def main() -> None:
    app()
