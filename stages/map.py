"""grasp-map: fitted human postures, synergies, grasp types and the iCub's preshaping policies -> robot hand
postures (Shadow, Allegro, LEAP from MuJoCo Menagerie; the iCub and an RBO Hand 3 approximation built here)."""

from __future__ import annotations

import pandas as pd

from graspflow.errors import InputError
from graspflow.fit.run import MODELS_FOLDER
from graspflow.io.artifacts import Column, Table
from graspflow.map.config import MapConfig
from graspflow.map.figures import FIGURES
from graspflow.map.keypoints import keypoint_grasps, map_keypoint_postures
from graspflow.map.policies import policy_tables
from graspflow.map.renders import render_grasps
from graspflow.map.run import (
    MAP_TABLES,
    Retargeter,
    final_postures,
    map_grasp_types,
    map_postures,
    map_sequences,
    map_synergies,
    retarget_errors,
)
from graspflow.map.synergy_grasps import map_synergy_grasps
from graspflow.pipeline.contract import (
    FileInput,
    Input,
    Outputs,
    Stage,
    StageContext,
    StageFileInput,
    StageResult,
    TableInput,
)
from graspflow.postures.joints import recorded_joints
from graspflow.robot.hand import load_hand
from graspflow.robot.human import HumanHand
from graspflow.robot.registry import LEFT, hand_spec, locate_model
from stages.common import joint_angles_input

POLICY_TABLES = ("temporal_primitives", "temporal_milestones", "temporal_policy")
RENDERED = "renders/human_beside_robot.png"


def _left_models(cfg: MapConfig) -> dict[str, str]:
    """hand -> its left model's name, for the hands whose left keypoint grasps go to a left model."""
    if cfg.keypoints is None:
        return {}
    return {name: f"{name}{LEFT}" for name in cfg.hands if hand_spec(name).left is not None}


def _model_files(config) -> list[Input]:
    """Each hand's model file, hashed like any input (a hand graspflow builds is part of its code)."""
    cfg = config.map
    names = [*cfg.hands, *(n for n in _left_models(cfg).values() if n not in cfg.hands)]
    files = [
        locate_model(hand_spec(name), path=cfg.models.get(name), menagerie_root=cfg.menagerie_root) for name in names
    ]
    return [FileInput(file) for file in files if file is not None]


def reads(config) -> list[Input]:
    cfg = config.map
    items: list[Input] = [
        joint_angles_input(config, cfg.source),
        TableInput("ingest", "trials"),
        TableInput("fit", "calibration"),
        StageFileInput("fit", MODELS_FOLDER),  # the calibrated hands, fit/models/<subject>.xml
    ]
    if cfg.synergies is not None:
        items.append(TableInput("decompose", "synergies", required=False))
    if cfg.synergy_grasp is not None and not (cfg.synergy_grasp.table == "synergies" and cfg.synergies is not None):
        items.append(TableInput("decompose", cfg.synergy_grasp.table, required=False))
    if cfg.policies is not None:
        items += [TableInput("decompose", t, required=False) for t in POLICY_TABLES]
    if cfg.keypoints is not None:
        items += [
            TableInput("ingest", "keypoints", required=False),
            TableInput("fit", "keypoint_angles", required=False),
        ]
    if cfg.grasp_types:
        items += [TableInput("taxonomy", "eigenspaces", required=False)]
        items += [TableInput("taxonomy", "eigenspace_basis", required=False)]
    return items + _model_files(config)


def run(ctx: StageContext) -> StageResult:
    cfg: MapConfig = ctx.section
    source = joint_angles_input(ctx.config, cfg.source)
    angles = ctx.read(source.stage, source.table)
    trials = ctx.read("ingest", "trials")
    models_dir = ctx.input_path(StageFileInput("fit", MODELS_FOLDER))
    joints, _ = recorded_joints(angles)
    subjects = sorted(set(angles["subject"].astype(str)))
    humans = {}
    for subject in subjects:
        path = models_dir / f"{subject}.xml"
        if not path.is_file():
            raise InputError(f"map: no fitted hand model {path}", hint="run the fit stage")
        humans[subject] = HumanHand.from_file(path)
    postures = final_postures(angles, trials, joints, cfg)
    if not len(postures):
        raise InputError("map: no grasp postures to map (every trial excluded or too short)")
    retargeters = {
        name: Retargeter(load_hand(name, path=cfg.models.get(name), menagerie_root=cfg.menagerie_root), cfg)
        for name in cfg.hands
    }
    left_models = {
        name: retargeters.get(left)
        or Retargeter(load_hand(left, path=cfg.models.get(left), menagerie_root=cfg.menagerie_root), cfg)
        for name, left in _left_models(cfg).items()
    }
    scales = {r.hand.name: r.hand.scale for r in [*retargeters.values(), *left_models.values()]}
    robot_postures, notes = map_postures(
        postures,
        joints,
        humans,
        retargeters,
        cfg.methods,
        ctx.progress("map hands x methods", len(cfg.hands) * len(cfg.methods)),
    )
    if cfg.render and "position" in cfg.methods:
        notes.append(
            render_grasps(
                ctx.output_path(RENDERED), postures, joints, robot_postures, humans, retargeters, cfg.figure_grasps
            )
        )
    if cfg.keypoints is not None and ctx.has("ingest", "keypoints"):
        grasps = keypoint_grasps(ctx.read("ingest", "keypoints"), trials, cfg.keypoints.max_grasps)
        fitted = ctx.read("fit", "keypoint_angles") if ctx.has("fit", "keypoint_angles") else None
        from_keypoints, keypoint_notes = map_keypoint_postures(grasps, fitted, retargeters, cfg.methods, left_models)
        robot_postures = pd.concat([robot_postures, from_keypoints], ignore_index=True)
        notes += keypoint_notes
    errors = retarget_errors(robot_postures, scales)
    tables = {"robot_postures": Table(robot_postures), "retarget_errors": Table(errors)}
    if cfg.synergies is not None and ctx.has("decompose", "synergies"):
        tables["robot_synergies"] = Table(
            map_synergies(ctx.read("decompose", "synergies"), retargeters, cfg.methods, cfg)
        )
    if cfg.synergy_grasp is not None and ctx.has("decompose", cfg.synergy_grasp.table):
        synergies = ctx.read("decompose", cfg.synergy_grasp.table)
        if (synergies["method"] == cfg.synergy_grasp.method).any():
            tables["robot_synergy_grasps"] = Table(
                map_synergy_grasps(synergies, cfg.synergy_grasp, retargeters, cfg.methods),
                {"posture": Column("", "open: mean - weights x PCs; grasp: mean + weights x PCs (eq. 1)")},
            )
        else:
            notes.append(f"no synergy grasp: decompose's {cfg.synergy_grasp.table} has no {cfg.synergy_grasp.method}")
    if cfg.grasp_types and ctx.has("taxonomy", "eigenspaces") and ctx.has("taxonomy", "eigenspace_basis"):
        grasp_types = map_grasp_types(
            ctx.read("taxonomy", "eigenspaces"),
            ctx.read("taxonomy", "eigenspace_basis"),
            humans,
            retargeters,
            cfg.methods,
        )
        tables["robot_grasp_types"] = Table(grasp_types)
    if cfg.sequences.trials:
        tables["robot_sequences"] = Table(map_sequences(angles, postures, joints, humans, retargeters, cfg))
    if cfg.policies is not None and all(ctx.has("decompose", t) for t in POLICY_TABLES):
        icub = retargeters["icub"].hand if "icub" in retargeters else load_hand("icub")  # the policy's own hand
        policies, note = policy_tables(
            *(ctx.read("decompose", t) for t in POLICY_TABLES),
            icub,
            retargeters,
            cfg.methods,
            tuple(cfg.policies.primitives),
        )
        tables["robot_policies"] = Table(policies)
        notes.append(note)
    summary = [
        f"{len(postures)} final postures of {len(subjects)} subject(s) onto {', '.join(cfg.hands)} "
        f"by {', '.join(cfg.methods)}",
        *(f"{name}: scale {r.hand.alignment.derivation}" for name, r in retargeters.items()),
        *(
            f"{row.hand}/{row.method}{' (keypoints)' if row.source == 'keypoints' else ''}: tip error median "
            f"{row.tip_error_median_m * 1000:.2f} mm, 95th {row.tip_error_p95_m * 1000:.2f} mm, "
            f"precision grasps kept {row.precision_kept:.0%}"
            for row in errors.itertuples()
        ),
        *notes,
    ]
    tables = {name: table for name, table in tables.items() if len(table.frame)}
    return StageResult(tables, summary)


STAGE = Stage(
    name="map",
    code_version="13",
    section=MapConfig,
    reads=reads,
    writes=Outputs(tables=MAP_TABLES, files=(RENDERED,)),
    run=run,
    figures=FIGURES,
    help=(
        "Map human grasps onto robot hands (Shadow, Allegro, LEAP from MuJoCo Menagerie; the iCub and an RBO Hand 3 "
        "approximation built with MjSpec): each grasp's final posture by the registry's joint table, by fingertip "
        "positions (damped least squares on mj_jacSite) and by DexPilot-style vectors; synergies, named "
        "eigenspaces and the iCub's preshaping policies too. Reads <run_dir>/fit (joint_angles and "
        "models/<subject>.xml), decompose synergies, keypoint_synergies and temporal_*, taxonomy eigenspaces; "
        "writes <run_dir>/map/robot_postures, robot_synergies, robot_synergy_grasps (the contactpose paper's Fig. 7 "
        "grasp), robot_grasp_types, robot_sequences, robot_policies, "
        "retarget_errors and figures."
    ),
)
