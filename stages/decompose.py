"""grasp-decompose: joint angles -> synergies (PCA, ICA, NMF, NMF-SC, k-means); robot demonstrations -> temporal
synergies and a preshaping policy (seed 002); multimodal grasp samples -> seed 003's Tables 1 and 2."""

from __future__ import annotations

import json

import pandas as pd
import pyarrow.parquet as pq

from graspflow.decompose import figures
from graspflow.decompose.run import (
    multimodal_tables,
    posture_synergies,
    select_postures,
    temporal_synergies,
)
from graspflow.errors import ArtifactError, InputError
from graspflow.hand.joints import ICUB9
from graspflow.io.artifacts import Table, artifact_path, read_table
from stages.common import StageContext, StageOutput, StageSpec, single_stage_app


def _angles_path(config):
    """keypoint_angles of fit; or joint_angles of fit (mocap) when fit runs, else of ingest (glove data)."""
    source = config.decompose.postures.source
    fit = config.stage_dir("fit")
    if source == "keypoint_angles":
        return artifact_path(fit, "keypoint_angles")
    if config.fit is not None or artifact_path(fit, "joint_angles").is_file():
        return artifact_path(fit, "joint_angles")
    return artifact_path(config.stage_dir("ingest"), "joint_angles")


def _inputs(config) -> list:
    cfg = config.decompose
    ingest = config.stage_dir("ingest")
    paths = ([_angles_path(config)] if cfg.methods else []) + [artifact_path(ingest, "trials")]
    if cfg.temporal is not None:
        paths += [artifact_path(ingest, "joint_angles"), artifact_path(ingest, "tactile")]
    if cfg.multimodal is not None:
        paths.append(cfg.multimodal.path)
    return list(dict.fromkeys(paths))


def _multimodal_shapes(path) -> dict:
    try:
        block = json.loads(pq.read_schema(path).metadata[b"graspflow"])
        return block["extra"]["shapes"]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: no image shapes in its provenance (expected the lab's multimodal table)") from exc


def run(ctx: StageContext) -> StageOutput:
    cfg = ctx.config.decompose
    seed = ctx.config.seed
    angles_path = _angles_path(ctx.config)
    trials_path = artifact_path(ctx.config.stage_dir("ingest"), "trials")
    for path in (angles_path, trials_path) if cfg.methods else (trials_path,):
        if not path.is_file():
            raise ArtifactError(f"{path}: not found", hint=f"run the {path.parent.name} stage first")
    tables, summary, figs = {}, [], {}
    if cfg.methods:
        keypoints = cfg.postures.source == "keypoint_angles"
        angles, trials = read_table(angles_path), read_table(trials_path)
        key = "participant" if keypoints else "subject"
        groups = (
            list(angles.groupby(key, sort=True)) if cfg.postures.per_subject and key in angles else [("all", angles)]
        )
        parts = []
        for subject, group in groups:
            X, joints = select_postures(group, trials, cfg, keypoints)
            part = posture_synergies(X, joints, cfg, seed)
            summary += [f"{subject}: {line}" if len(groups) > 1 else line for line in part.summary]
            parts.append((subject, part))
        for name in parts[0][1].tables:
            frames = [p.tables[name].frame.assign(subject=str(subject)) for subject, p in parts]
            tables[name] = Table(pd.concat(frames, ignore_index=True), parts[0][1].tables[name].columns)
        result = parts[0][1]  # the figures show the first subject (or the pooled postures)
        if "pca" in result.synergies:
            figs["pca_cumulative_variance"] = figures.cumulative_variance(result.synergies["pca"])
            figs["pca_posture_strips"] = figures.posture_strips(result.synergies["pca"], joints)
        if "ica" in result.synergies:
            figs["ica_posture_strips"] = figures.posture_strips(result.synergies["ica"], joints, components=3)
    if cfg.temporal is not None:
        ingest = ctx.config.stage_dir("ingest")
        tactile_path = artifact_path(ingest, "tactile")
        tactile = read_table(tactile_path) if tactile_path.is_file() else None
        demonstrations = read_table(artifact_path(ingest, "joint_angles"))
        trials = read_table(trials_path)
        temporal = temporal_synergies(demonstrations, tactile, cfg.temporal, ICUB9, seed, trials)
        tables.update(temporal.tables)
        summary += temporal.summary
        figs["temporal_rmse"] = figures.rmse_heatmap(temporal.temporal["rmse"], ICUB9)
        figs["temporal_policy_splines"] = figures.policy_splines(temporal.temporal)
    if cfg.multimodal is not None:
        path = cfg.multimodal.path
        frame = read_table(path)
        multimodal = multimodal_tables(
            frame, _multimodal_shapes(path), cfg.multimodal, seed, ctx.progress("multimodal fits")
        )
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
