"""grasp-decompose: joint angles -> synergies (PCA, ICA, NMF, NMF-SC, k-means); robot demonstrations -> temporal
synergies and a preshaping policy (seed 002); multimodal grasp samples -> seed 003's Tables 1 and 2."""

from __future__ import annotations

from graspflow.decompose import figures
from graspflow.decompose.run import multimodal_tables, postural_synergies, temporal_synergies
from graspflow.errors import ArtifactError, InputError
from graspflow.hand.joints import ICUB9
from graspflow.io.artifacts import artifact_path, read_provenance, read_table
from stages.common import StageContext, StageOutput, StageSpec, joint_angles_input, single_stage_app


def _angles_path(config):
    """keypoint_angles of fit (ContactPose), or the joint angles (fit's, else ingest's for glove data)."""
    if config.decompose.postures.source == "keypoint_angles":
        return artifact_path(config.stage_dir("fit"), "keypoint_angles")
    return joint_angles_input(config, "auto")


def _inputs(config) -> list:
    cfg = config.decompose
    ingest = config.stage_dir("ingest")
    paths = ([_angles_path(config)] if cfg.methods else []) + [artifact_path(ingest, "trials")]
    if cfg.temporal is not None:
        paths += [artifact_path(ingest, "joint_angles"), artifact_path(ingest, "tactile")]
    if cfg.multimodal is not None:
        paths.append(cfg.multimodal.path)
    return list(dict.fromkeys(paths))


def run(ctx: StageContext) -> StageOutput:
    cfg = ctx.config.decompose
    seed = ctx.config.seed
    angles_path = _angles_path(ctx.config)
    ingest = ctx.config.stage_dir("ingest")
    trials_path = artifact_path(ingest, "trials")
    for path in (angles_path, trials_path) if cfg.methods else (trials_path,):
        if not path.is_file():
            raise ArtifactError(f"{path}: not found", hint=f"run the {path.parent.name} stage first")
    tables, summary, figs = {}, [], {}
    trials = read_table(trials_path)
    if cfg.methods:
        result = postural_synergies(read_table(angles_path), trials, cfg, seed)
        tables.update(result.tables)
        summary += result.summary
        if "pca" in result.synergies:
            figs["pca_cumulative_variance"] = figures.cumulative_variance(result.synergies["pca"])
            figs["pca_posture_strips"] = figures.posture_strips(result.synergies["pca"], result.joints)
        if "ica" in result.synergies:
            figs["ica_posture_strips"] = figures.posture_strips(result.synergies["ica"], result.joints, components=3)
    if cfg.temporal is not None:
        tactile_path = artifact_path(ingest, "tactile")
        tactile = read_table(tactile_path) if tactile_path.is_file() else None
        demonstrations = read_table(artifact_path(ingest, "joint_angles"))
        temporal = temporal_synergies(demonstrations, tactile, cfg.temporal, ICUB9, seed, trials)
        tables.update(temporal.tables)
        summary += temporal.summary
        figs["temporal_rmse"] = figures.rmse_heatmap(temporal.temporal["rmse"], ICUB9)
        figs["temporal_policy_splines"] = figures.policy_splines(temporal.temporal)
    if cfg.multimodal is not None:
        path = cfg.multimodal.path
        shapes = read_provenance(path).get("extra", {}).get("shapes")
        if shapes is None:
            raise InputError(f"{path}: no image shapes in its provenance (expected the lab's multimodal table)")
        multimodal = multimodal_tables(read_table(path), shapes, cfg.multimodal, seed, ctx.progress("multimodal fits"))
        tables.update(multimodal.tables)
        summary += multimodal.summary
        figs["multimodal_table1"] = figures.multimodal_bars(multimodal.tables["multimodal_table1"].frame)
    return StageOutput(tables, summary, figs)


STAGE = StageSpec(name="decompose", code_version="3", input_files=_inputs, run=run)

HELP = (
    "Decompose joint angles into synergies: PCA and ICA (seed 001), NMF, NMF with sparseness constraints (Hoyer) "
    "and k-means prototypes; robot demonstrations into temporal synergies and a preshaping policy (seed 002); "
    "multimodal grasp samples into seed 003's Tables 1 and 2. Reads <run_dir>/fit and ingest artifacts, writes "
    "<run_dir>/decompose/synergies, pca_variance, temporal_*, multimodal_table1/2 and figures."
)
app = single_stage_app(STAGE, HELP)


def main() -> None:
    app()
