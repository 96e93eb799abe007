"""grasp-fit: marker recordings -> calibrated hand model -> joint angles per frame (EKF)."""

from __future__ import annotations

from graspflow.errors import ArtifactError
from graspflow.fit.run import fit_markers
from graspflow.io.artifacts import artifact_path, read_table
from stages.common import StageContext, StageOutput, StageSpec, single_stage_app


def _inputs(config) -> list:
    return [artifact_path(config.stage_dir("ingest"), name) for name in ("markers", "trials")]


def run(ctx: StageContext) -> StageOutput:
    markers_path, trials_path = _inputs(ctx.config)
    if not markers_path.is_file():
        raise ArtifactError(f"{markers_path}: no markers artifact", hint="the fit stage needs marker sources in ingest")
    markers = read_table(markers_path)
    trials = read_table(trials_path)
    progress = ctx.progress("fit trials")
    result = fit_markers(markers, trials, ctx.config.fit, ctx.config.seed, progress=progress)
    return StageOutput(result.tables, result.summary)


STAGE = StageSpec(name="fit", code_version="1", input_files=_inputs, run=run)

HELP = (
    "Calibrate each subject's hand model (bone lengths, marker offsets, soft-tissue coefficients) and "
    "identify every trial's joint angles with an EKF; reads <run_dir>/ingest/markers.parquet and trials.parquet, "
    "writes <run_dir>/fit/joint_angles, residuals, calibration."
)
app = single_stage_app(STAGE, HELP)


def main() -> None:
    app()
