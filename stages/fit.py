"""grasp-fit: marker recordings -> calibrated hand model -> joint angles per frame (EKF)."""

from __future__ import annotations

from graspflow.errors import ArtifactError
from graspflow.fit.config import FitConfig
from graspflow.fit.figures import FIGURES
from graspflow.fit.run import FIT_TABLES, MODELS_FOLDER, fit_markers
from graspflow.fit.static import KEYPOINT_TABLES, fit_keypoints
from graspflow.hand.mjcf import to_mjcf
from graspflow.pipeline.contract import Outputs, Stage, StageContext, StageResult, TableInput


def reads(config) -> list[TableInput]:
    """trials, and whichever of markers and keypoints ingest wrote (at least one of them is needed)."""
    optional = ["markers"] + (["keypoints"] if config.fit.keypoints else [])
    return [TableInput("ingest", "trials")] + [TableInput("ingest", t, required=False) for t in optional]


def run(ctx: StageContext) -> StageResult:
    has = {t: ctx.has("ingest", t) for t in ("markers", "keypoints")}
    if not has["markers"] and not (ctx.section.keypoints and has["keypoints"]):
        raise ArtifactError(
            f"{ctx.folders['ingest']}: no markers or keypoints to fit",
            hint="the fit stage needs marker or ContactPose sources in ingest",
        )
    tables, summary = {}, []
    if has["markers"]:
        result = fit_markers(
            ctx.read("ingest", "markers"),
            ctx.read("ingest", "trials"),
            ctx.section,
            ctx.config.seed,
            progress=ctx.progress("fit trials"),
        )
        tables.update(result.tables)
        summary += result.summary
        for subject, model in result.models.items():
            ctx.output_path(f"{MODELS_FOLDER}/{subject}.xml").write_text(to_mjcf(model, name=f"hand_{subject}"))
    if ctx.section.keypoints and has["keypoints"]:
        result = fit_keypoints(ctx.read("ingest", "keypoints"), executor=ctx.section.executor)
        tables.update(result.tables)
        summary += result.summary
    return StageResult(tables, summary)


STAGE = Stage(
    name="fit",
    code_version="14",
    section=FitConfig,
    reads=reads,
    writes=Outputs(
        tables=FIT_TABLES + KEYPOINT_TABLES,
        files=(f"{MODELS_FOLDER}/*.xml",),
    ),
    run=run,
    figures=FIGURES,
    help=(
        "Calibrate each subject's hand model (bone lengths, marker offsets, soft-tissue coefficients) and "
        "identify every trial's joint angles with an EKF; reads <run_dir>/ingest/markers.parquet and trials.parquet, "
        "writes <run_dir>/fit/joint_angles, residuals, calibration; ContactPose keypoints are fitted to contactpose23 "
        "(keypoint_angles, keypoint_residuals)."
    ),
)
