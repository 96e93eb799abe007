"""grasp-fit: marker recordings -> calibrated hand model -> joint angles per frame (EKF)."""

from __future__ import annotations

from graspflow.errors import ArtifactError
from graspflow.fit.config import FitConfig
from graspflow.fit.figures import angle_traces, residual_per_marker
from graspflow.fit.run import FIT_TABLES, MODELS_FOLDER, fit_markers
from graspflow.fit.static import KEYPOINT_TABLES, fit_keypoints
from graspflow.hand.mjcf import to_mjcf
from graspflow.pipeline.contract import Outputs, Stage, StageContext, StageResult, TableInput

TRACE_JOINTS = ["thumb_cmc_abd", "index_mcp_flex", "index_pip_flex", "middle_mcp_flex", "little_pip_flex"]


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
    tables, summary, files = {}, [], {}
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
        files = {
            f"{MODELS_FOLDER}/{subject}.xml": to_mjcf(m, name=f"hand_{subject}") for subject, m in result.models.items()
        }
    if ctx.section.keypoints and has["keypoints"]:
        result = fit_keypoints(ctx.read("ingest", "keypoints"), executor=ctx.section.executor)
        tables.update(result.tables)
        summary += result.summary
    return StageResult(tables, summary, files)


STAGE = Stage(
    name="fit",
    code_version="13",
    section=FitConfig,
    reads=reads,
    writes=Outputs(
        tables=FIT_TABLES + KEYPOINT_TABLES,
        files=(f"{MODELS_FOLDER}/*.xml",),
    ),
    run=run,
    figures={
        "residual_per_marker": lambda t: residual_per_marker(t["residuals"]) if "residuals" in t else None,
        "angle_traces": lambda t: angle_traces(t["joint_angles"], TRACE_JOINTS) if "joint_angles" in t else None,
    },
    help=(
        "Calibrate each subject's hand model (bone lengths, marker offsets, soft-tissue coefficients) and "
        "identify every trial's joint angles with an EKF; reads <run_dir>/ingest/markers.parquet and trials.parquet, "
        "writes <run_dir>/fit/joint_angles, residuals, calibration; ContactPose keypoints are fitted to contactpose23 "
        "(keypoint_angles, keypoint_residuals)."
    ),
)
