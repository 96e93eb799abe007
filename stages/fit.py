"""grasp-fit: marker recordings -> calibrated hand model -> joint angles per frame (EKF)."""

from __future__ import annotations

from graspflow.errors import ArtifactError
from graspflow.fit.figures import angle_traces, residual_per_marker
from graspflow.fit.run import fit_markers
from graspflow.fit.static import fit_keypoints
from graspflow.hand.mjcf import to_mjcf
from graspflow.io.artifacts import artifact_path, read_table
from stages.common import StageContext, StageOutput, StageSpec, single_stage_app

TRACE_JOINTS = ["thumb_cmc_abd", "index_mcp_flex", "index_pip_flex", "middle_mcp_flex", "little_pip_flex"]


def _inputs(config) -> list:
    """The ingest tables this stage reads: trials, and markers and/or keypoints where ingest wrote them."""
    folder = config.stage_dir("ingest")
    names = ["trials", "markers"] + (["keypoints"] if config.fit.keypoints else [])
    return [artifact_path(folder, n) for n in names if n == "trials" or artifact_path(folder, n).is_file()]


def run(ctx: StageContext) -> StageOutput:
    paths = {p.stem: p for p in _inputs(ctx.config)}
    if not paths["trials"].is_file():
        raise ArtifactError(f"{paths['trials']}: no trials artifact", hint="run the ingest stage first")
    if "markers" not in paths and "keypoints" not in paths:
        raise ArtifactError(
            f"{paths['trials'].parent}: no markers or keypoints to fit",
            hint="the fit stage needs marker or ContactPose sources in ingest",
        )
    tables, summary, figures, files = {}, [], {}, {}
    if "markers" in paths:
        trials = read_table(paths["trials"])
        result = fit_markers(
            read_table(paths["markers"]), trials, ctx.config.fit, ctx.config.seed, progress=ctx.progress("fit trials")
        )
        tables.update(result.tables)
        summary += result.summary
        figures["residual_per_marker"] = residual_per_marker(result.tables["residuals"].frame)
        figures["angle_traces"] = angle_traces(result.tables["joint_angles"].frame, TRACE_JOINTS)
        files.update(
            {
                f"models/{subject}.xml": to_mjcf(model, name=f"hand_{subject}")
                for subject, model in result.models.items()
            }
        )
    if "keypoints" in paths:
        executor = ctx.config.fit.executor
        result = fit_keypoints(read_table(paths["keypoints"]), workers=getattr(executor, "workers", 1))
        tables.update(result.tables)
        summary += result.summary
    return StageOutput(tables, summary, figures, files)


STAGE = StageSpec(name="fit", code_version="9", input_files=_inputs, run=run)

HELP = (
    "Calibrate each subject's hand model (bone lengths, marker offsets, soft-tissue coefficients) and "
    "identify every trial's joint angles with an EKF; reads <run_dir>/ingest/markers.parquet and trials.parquet, "
    "writes <run_dir>/fit/joint_angles, residuals, calibration; ContactPose keypoints are fitted to contactpose23 "
    "(keypoint_angles, keypoint_residuals)."
)
app = single_stage_app(STAGE, HELP)


def main() -> None:
    app()
