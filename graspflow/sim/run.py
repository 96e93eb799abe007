"""The simulate stage's computation: every hand grasps every object in every mode (the kinaesthetic paper's Table I)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd

from graspflow.config.executors import JoblibExecutor, map_jobs
from graspflow.errors import InputError
from graspflow.robot.hand import RobotHand, load_hand
from graspflow.sim.config import ApproachOverride, JitterOptions, SimulateConfig
from graspflow.sim.preshapes import (
    SYNERGY_GRASPS_HINT,
    SYNERGY_GRASPS_MISSING,
    grasp_type_preshape,
    policy_preshape,
    recorded_preshape,
    synergy_grasp,
)
from graspflow.sim.pull import DIRECTIONS, PullSettings
from graspflow.sim.scene import ObjectSpec, approach_pose, build_scene
from graspflow.sim.snapshots import snapshot, why_unavailable
from graspflow.sim.sweeps import jitter_approach, jitter_rng
from graspflow.sim.trial import TrialResult, TrialSettings, run_trial

GRAVITY = 9.81
DEXGRASPBENCH_FORCE_PER_KG = 10.0  # N per kg of object: its test force along each axis


def failure(result: TrialResult) -> str:
    """Why a trial failed ('' when the object was lifted)."""
    if result.lifted:
        return ""
    if result.rise_m < -0.01:
        return "knocked over"
    if result.enveloping is not None and not result.enveloping.success:
        return f"not lifted (enveloping ended at the {result.enveloping.ended_by})"
    return "not lifted"


@dataclass(frozen=True)
class TrialJob:
    """One trial to run: the hand (by name, as a worker loads it), the object, the preshape, the approach."""

    hand: str
    obj: ObjectSpec
    mode: str
    k: int
    preshape: np.ndarray
    rotation: np.ndarray
    origin: np.ndarray
    sample: int = 0  # the jitter sample
    shift_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turn_rad: float = 0.0
    turns_deg: tuple[float, ...] | None = None  # the object's own approach turns (None: the trial's)
    sweep: str = ""  # "" for the Table I grid, else the swept variable: friction or mass_kg
    grasped: ObjectSpec | None = None  # the object as grasped, when only the pulls see ``obj``'s values
    snapshot: bool = False  # draw the state after the lift and hold
    grasp_type: str = ""  # the object's grasp type, in the modes that preshape by it
    grasp: np.ndarray | None = None  # the posture the hand closes to after the approach (mode synergy)


SNAPSHOT = "_snapshot"  # a snapshot trial's image in its row, until grasp_grid takes it out


@dataclass(frozen=True)
class HandSource:
    """Where a worker process finds a hand (the RobotHand itself holds an MjSpec, which does not pickle)."""

    name: str
    path: Path | None
    menagerie_root: Path | None


@cache
def _worker_hand(source: HandSource) -> RobotHand:
    return load_hand(source.name, path=source.path, menagerie_root=source.menagerie_root)


def trial_row(job: TrialJob, result: TrialResult, seconds: float) -> dict:
    obj = job.obj
    row = {
        "hand": job.hand,
        "object": obj.name,
        "mode": job.mode,
        "k": job.k,
        "grasp_type": job.grasp_type,
        "mu": obj.friction,
        "mass_kg": obj.mass,
        "sweep": job.sweep,
        "jitter": job.sample,
        "jitter_shift_m": float(np.linalg.norm(job.shift_m)),
        "jitter_turn_deg": float(np.rad2deg(job.turn_rad)),
        "lifted": result.lifted,
        "rise_m": result.rise_m,
        "grade": result.grade,
        "weakest_slip_n": result.weakest_n,
        "weakest_over_weight": result.weakest_n / (obj.mass * GRAVITY),
        # DexGraspBench's test on the pull ramp: the grip holds 10 m N (m in kg) in all six directions
        "success": bool(result.lifted and result.weakest_n >= DEXGRASPBENCH_FORCE_PER_KG * obj.mass),
        "enveloping_success": None if result.enveloping is None else result.enveloping.success,
        "stationary_joints": None if result.enveloping is None else result.enveloping.stationary,
        "stationary_needed": None if result.enveloping is None else result.enveloping.needed,
        "enveloping_s": None if result.enveloping is None else result.enveloping.seconds,
        "contacts": result.contacts,
        "penetration_m": result.penetration_m,
        "q1": result.q1,
        "failure": failure(result),
        "wall_s": seconds,
        "steps": result.steps,
        "approach_turn_deg": result.turn_deg,
        "start_raised_m": result.raised_m,
        "start_backoff_m": result.backoff_m,
        "start_overlap_m": result.start_overlap_m,
        "start_in_collision": result.start_in_collision,
    }
    pulls = {p.direction: p for p in result.pulls}
    for direction in DIRECTIONS:
        key = direction.replace("+", "plus_").replace("-", "minus_")
        row[f"slip_{key}_n"] = pulls[direction].slip_force_n if direction in pulls else np.nan
        row[f"onset_{key}_n"] = pulls[direction].onset_force_n if direction in pulls else np.nan
    return row


def run_job(job: TrialJob, hand: RobotHand | HandSource, settings: TrialSettings) -> dict:
    """One trial's row; a worker process passes a HandSource and loads the hand once."""
    hand = _worker_hand(hand) if isinstance(hand, HandSource) else hand
    grasped = job.obj
    if job.grasped is not None:
        grasped, settings = job.grasped, replace(settings, pull_mu=job.obj.friction, pull_mass_kg=job.obj.mass)
    if job.turns_deg is not None:
        settings = replace(settings, approach_turns_deg=job.turns_deg)
    begin = time.perf_counter()
    scene = build_scene(hand, grasped, job.rotation, job.origin)
    image = []
    after_hold = (lambda model, data: image.append(snapshot(model, data, scene.object_body))) if job.snapshot else None
    result = run_trial(scene, hand, job.preshape, settings, after_hold, job.grasp)
    row = trial_row(job, result, time.perf_counter() - begin)
    if job.snapshot:
        row[SNAPSHOT] = image[0] if image[0] is not None else why_unavailable()
    return row


Preshapes = Callable[[str, int, str], np.ndarray]  # (mode, k, object) -> the preshape's joint values


def _jobs_for(
    name: str,
    obj: ObjectSpec,
    modes: list[tuple[str, int]],
    preshape: Preshapes,
    hand: RobotHand,
    cfg: SimulateConfig,
    jitter: JitterOptions,
    seed: int,
    sweep: str = "",
    grasped: ObjectSpec | None = None,
) -> list[TrialJob]:
    override = cfg.approach.get(obj.name, ApproachOverride())
    clearance = override.clearance_m or cfg.clearance_m
    rotation, origin = approach_pose(hand, grasped or obj, clearance, override.direction, override.height_m)
    turns = None if override.turns_deg is None else tuple(override.turns_deg)
    jobs = []
    for mode, k in modes:
        shape = preshape(mode, k, obj.name)
        for sample in range(jitter.samples):
            pose, shift, turn = (rotation, origin), np.zeros(3), 0.0
            if jitter.position_m > 0 or jitter.angle_deg > 0:
                # the same samples at every value of a sweep: each jittered grasp is compared with itself
                rng = jitter_rng(seed, name, obj.name, mode, str(k), sweep, sample=sample)
                *pose, shift, turn = jitter_approach(rotation, origin, obj, rng, jitter.position_m, jitter.angle_deg)
            typed = cfg.grasp_types[obj.name] if mode in ("grasp_type", "posture") else ""
            job = TrialJob(name, obj, mode, k, shape, *pose, sample, tuple(shift), turn, turns, sweep, grasped)
            jobs.append(replace(job, grasp_type=typed))
    return jobs


def _preshapes(name: str, hand: RobotHand, cfg: SimulateConfig, tables: Mapping[str, pd.DataFrame]) -> Preshapes:
    """The hand's preshape of each mode, k and object, from map's tables (looked up once each)."""
    found: dict[tuple[str, int, str], np.ndarray] = {}

    def preshape(mode: str, k: int, obj: str) -> np.ndarray:
        key = (mode, k, obj if mode in ("grasp_type", "posture") else "")
        if key not in found:
            if mode == "enveloping":
                found[key] = hand.open
            elif mode == "policy":
                found[key] = policy_preshape(tables["robot_policies"], hand, name, cfg.policy_object, k)
            elif mode == "grasp_type":
                table = tables["robot_grasp_types"]
                found[key] = grasp_type_preshape(table, hand, name, cfg.grasp_types[obj], cfg.preshape_method)
            else:
                table = tables["robot_postures"]
                found[key] = recorded_preshape(table, hand, name, cfg.grasp_types[obj], cfg.preshape_method)
        return found[key]

    return preshape


SNAPSHOT_MODES = ("enveloping", "synergy")


def _synergy_jobs(name: str, hand: RobotHand, cfg: SimulateConfig, grasps: pd.DataFrame, seed: int) -> list[TrialJob]:
    """The Fig. 7 synergy's trials of one hand: the approach with the open end of the synergy, then the close
    along it to the grasp."""
    opened, closed = synergy_grasp(grasps, hand, name, cfg.synergy_method(name))
    jobs = []
    for obj in (cfg.object_spec(o) for o in cfg.synergy_grasps.objects):
        found = _jobs_for(name, obj, [("synergy", 0)], lambda *_: opened, hand, cfg, cfg.jitter, seed)
        jobs += [replace(job, grasp=closed) for job in found]
    return jobs


def trial_jobs(
    hands: Mapping[str, RobotHand], cfg: SimulateConfig, tables: Mapping[str, pd.DataFrame], seed: int = 0
) -> list[TrialJob]:
    """The Table I grid (every hand, object and mode, each policy k, times the jitter samples), the synergy
    grasps, then the sweeps (one grasp per hand and object while the object's friction or mass changes).
    ``tables`` holds the map tables that the modes preshape from (:attr:`SimulateConfig.map_tables`)."""
    missing = [t for t in cfg.map_tables if t not in tables]
    if "robot_synergy_grasps" in missing:
        raise InputError(SYNERGY_GRASPS_MISSING, hint=SYNERGY_GRASPS_HINT)
    if missing:
        raise InputError(f"simulate: the modes need map's {missing[0]}", hint="run the map stage with it")
    modes = [(mode, k) for mode in cfg.modes for k in (cfg.policy_k if mode == "policy" else [0])]
    jobs = []
    for name, hand in hands.items():
        preshape = _preshapes(name, hand, cfg, tables)
        for obj in cfg.object_specs(name):
            jobs += _jobs_for(name, obj, modes, preshape, hand, cfg, cfg.jitter, seed)
        if name in cfg.synergy_hands():
            jobs += _synergy_jobs(name, hand, cfg, tables["robot_synergy_grasps"], seed)
        sweeps = cfg.sweeps
        if sweeps is None or (sweeps.hands is not None and name not in sweeps.hands):
            continue
        mode = [(sweeps.mode, sweeps.k if sweeps.mode == "policy" else 0)]
        for base in (cfg.object_spec(o) for o in sweeps.objects):
            grasped = base if sweeps.during == "pulls" else None
            for friction in sweeps.friction:
                obj = replace(base, friction=friction)
                jobs += _jobs_for(name, obj, mode, preshape, hand, cfg, sweeps.jitter, seed, "friction", grasped)
            for mass in sweeps.mass_kg:
                obj = replace(base, mass=mass)
                jobs += _jobs_for(name, obj, mode, preshape, hand, cfg, sweeps.jitter, seed, "mass_kg", grasped)
    if cfg.render:  # one snapshot per hand, object and mode drawn: its nominal trial of the grid
        jobs = [
            replace(j, snapshot=True) if j.sweep == "" and j.mode in SNAPSHOT_MODES and j.sample == 0 else j
            for j in jobs
        ]
    return jobs


def _work(
    jobs: list[TrialJob], hands: Mapping[str, RobotHand], cfg: SimulateConfig, sources: Mapping[str, HandSource] | None
) -> list[tuple]:
    """``run_job``'s arguments for each job: the hand itself in process, else where a worker finds it, and
    the trial settings of the config."""
    in_process = isinstance(cfg.executor, JoblibExecutor) and cfg.executor.workers == 1
    if not in_process and sources is None:
        raise ValueError("grasp_grid: workers need the hands' sources")
    pull = PullSettings(rate_n_per_s=cfg.pull.rate_n_per_s, max_force_n=cfg.pull.max_force_n)
    return [
        (
            job,
            hands[job.hand] if in_process else sources[job.hand],
            TrialSettings(force_scale=cfg.force_scale.get(job.hand, 1.0), pull=pull, rollout_pulls=cfg.pull.rollout),
        )
        for job in jobs
    ]


def grasp_grid(
    hands: Mapping[str, RobotHand],
    cfg: SimulateConfig,
    tables: Mapping[str, pd.DataFrame],
    progress: Callable | None = None,
    seed: int = 0,
    sources: Mapping[str, HandSource] | None = None,
    snapshots: dict | None = None,
) -> pd.DataFrame:
    """Every trial of :func:`trial_jobs`, in that order, on the config's executor (``sources`` tell worker
    processes where the hands are); ``progress(description, total)`` makes the progress bar. Each snapshot
    trial puts (its image, or the reason none could be drawn; whether it lifted) into ``snapshots`` by
    (hand, object, mode)."""
    jobs = trial_jobs(hands, cfg, tables, seed)
    work = _work(jobs, hands, cfg, sources)
    bar = progress("grasp trials", len(work)) if progress else (lambda items: items)
    rows = map_jobs(cfg.executor, run_job, work, bar)
    for row in rows:
        if SNAPSHOT in row and snapshots is not None:
            snapshots[row["hand"], row["object"], row["mode"]] = (row[SNAPSHOT], row["lifted"])
        row.pop(SNAPSHOT, None)
    return pd.DataFrame(rows)


def failure_snapshots(
    hands: Mapping[str, RobotHand],
    cfg: SimulateConfig,
    tables: Mapping[str, pd.DataFrame],
    grasps: pd.DataFrame,
    seed: int = 0,
    sources: Mapping[str, HandSource] | None = None,
) -> dict[str, tuple[str, object]]:
    """Per failure reason of the Table I grid's trials (``grasps``, as :func:`grasp_grid` returned them),
    its first trial run again with a snapshot: reason -> (the trial's label, its image or why none was
    drawn). The trials are deterministic, so the rerun is the trial that failed."""
    jobs = trial_jobs(hands, cfg, tables, seed)
    grid = grasps[(grasps["sweep"] == "") & (grasps["failure"] != "")]
    first = grid.groupby("failure", sort=False).head(1)
    again = [replace(jobs[index], snapshot=True) for index in first.index]
    rows = map_jobs(cfg.executor, run_job, _work(again, hands, cfg, sources), lambda items: items)
    found = {}
    for row in rows:
        mode = f"k = {row['k']}" if row["mode"] == "policy" else row["mode"]
        label = f"{row['hand']}, {row['object'].replace('_', ' ')}, {mode}"
        found[row["failure"] or "lifted on the rerun"] = (label, row[SNAPSHOT])
    return found
