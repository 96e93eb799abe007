"""grasp-decompose: joint angles -> synergies (PCA, ICA, NMF, NMF-SC, k-means); robot demonstrations -> temporal
synergies and a preshaping policy (the kinaesthetic paper); multimodal grasp samples -> the multimodal paper's
Tables 1 and 2."""

from __future__ import annotations

from graspflow.decompose.config import DecomposeConfig
from graspflow.decompose.figures import FIGURES
from graspflow.decompose.run import DECOMPOSE_TABLES, multimodal_tables, postural_synergies, temporal_synergies
from graspflow.errors import InputError
from graspflow.io.artifacts import read_provenance, read_table
from graspflow.pipeline.contract import FileInput, Input, Outputs, Stage, StageContext, StageResult, TableInput
from stages.common import joint_angles_input


def _postures_input(config) -> TableInput:
    """fit's keypoint_angles (ContactPose), or the joint angles (fit's, else ingest's for glove data)."""
    if config.decompose.postures.source == "keypoint_angles":
        return TableInput("fit", "keypoint_angles")
    return joint_angles_input(config, config.decompose.postures.source)


def reads(config) -> list[Input]:
    cfg = config.decompose
    items: list[Input] = [_postures_input(config)] if cfg.methods else []
    if cfg.keypoints is not None:
        items.append(TableInput("fit", "keypoint_angles"))
    items.append(TableInput("ingest", "trials"))
    if cfg.temporal is not None:
        items += [TableInput("ingest", "joint_angles"), TableInput("ingest", "tactile", required=False)]
    if cfg.multimodal is not None:
        items.append(FileInput(cfg.multimodal.path))
    return list(dict.fromkeys(items))


def run(ctx: StageContext) -> StageResult:
    cfg = ctx.section
    seed = ctx.config.seed
    tables, summary = {}, []
    trials = ctx.read("ingest", "trials")
    if cfg.methods:
        source = _postures_input(ctx.config)
        result = postural_synergies(ctx.read(source.stage, source.table), trials, cfg, seed)
        tables.update(result.tables)
        summary += result.summary
    if cfg.keypoints is not None:
        keypoint_cfg = cfg.model_copy(update={"postures": cfg.keypoints})
        result = postural_synergies(ctx.read("fit", "keypoint_angles"), trials, keypoint_cfg, seed)
        tables.update({f"keypoint_{name}": table for name, table in result.tables.items()})
        summary += [f"keypoint_angles: {line}" for line in result.summary]
    if cfg.temporal is not None:
        tactile = ctx.read("ingest", "tactile") if ctx.has("ingest", "tactile") else None
        temporal = temporal_synergies(ctx.read("ingest", "joint_angles"), tactile, cfg.temporal, seed, trials)
        tables.update(temporal.tables)
        summary += temporal.summary
    if cfg.multimodal is not None:
        path = cfg.multimodal.path
        shapes = read_provenance(path).get("extra", {}).get("shapes")
        if shapes is None:
            raise InputError(f"{path}: no image shapes in its provenance (expected the lab's multimodal table)")
        multimodal = multimodal_tables(
            read_table(path), shapes, cfg.multimodal, seed, ctx.progress("multimodal fits"), cfg.executor
        )
        tables.update(multimodal.tables)
        summary += multimodal.summary
    return StageResult(tables, summary)


STAGE = Stage(
    name="decompose",
    code_version="10",
    section=DecomposeConfig,
    reads=reads,
    writes=Outputs(tables=DECOMPOSE_TABLES),
    run=run,
    figures=FIGURES,
    help=(
        "Decompose joint angles into synergies: PCA and ICA (the contactpose paper), NMF, NMF with sparseness "
        "constraints "
        "(Hoyer) and k-means prototypes; robot demonstrations into temporal synergies and a preshaping policy "
        "(the kinaesthetic paper); multimodal grasp samples into the multimodal paper's Tables 1 and 2. Reads "
        "<run_dir>/fit and ingest "
        "artifacts, writes <run_dir>/decompose/synergies, pca_variance, keypoint_* (the ContactPose keypoint "
        "angles as a second source), temporal_*, multimodal_table1/2 and figures."
    ),
)
