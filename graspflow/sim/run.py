"""The simulate stage's computation: every hand grasps every object in every mode (seed 002 Table I)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd

from graspflow.errors import InputError
from graspflow.map.policies import takes_encoders
from graspflow.robot.hand import RobotHand
from graspflow.sim.config import SimulateConfig
from graspflow.sim.pull import DIRECTIONS, PullSettings
from graspflow.sim.scene import ObjectSpec, build_scene, side_approach
from graspflow.sim.trial import TrialResult, TrialSettings, run_trial

GRAVITY = 9.81


def policy_preshape(policies: pd.DataFrame, hand: RobotHand, name: str, obj: str, k: int) -> np.ndarray:
    """The end of the hand's k-primitive policy for ``obj`` (map's ``robot_policies``): by the hand's own
    ``icub9`` table where it has one (the iCub), else by fingertip retargeting."""
    method = "joint" if takes_encoders(hand) else "position"
    rows = policies[(policies["hand"] == name) & (policies["method"] == method) & (policies["object"] == obj)]
    rows = rows[rows["k"] == k]
    if rows.empty:
        raise InputError(f"simulate: robot_policies has no {method} policy of {obj!r} with k = {k} for {name}")
    last = rows.loc[rows["t"].idxmax()]
    return last[[f"q_{j}" for j in hand.joints]].to_numpy(dtype=float)


def failure(result: TrialResult) -> str:
    """Why a trial failed ('' when the object was lifted)."""
    if result.lifted:
        return ""
    if result.rise_m < -0.01:
        return "knocked over"
    if result.enveloping is not None and not result.enveloping.success:
        return f"not lifted (enveloping ended at the {result.enveloping.ended_by})"
    return "not lifted"


def trial_row(name: str, obj: ObjectSpec, mode: str, k: int, result: TrialResult, seconds: float) -> dict:
    row = {
        "hand": name,
        "object": obj.name,
        "mode": mode,
        "k": k,
        "mu": obj.friction,
        "mass_kg": obj.mass,
        "lifted": result.lifted,
        "rise_m": result.rise_m,
        "grade": result.grade,
        "weakest_slip_n": result.weakest_n,
        "weakest_over_weight": result.weakest_n / (obj.mass * GRAVITY),
        "enveloping_success": None if result.enveloping is None else result.enveloping.success,
        "stationary_joints": None if result.enveloping is None else result.enveloping.stationary,
        "stationary_needed": None if result.enveloping is None else result.enveloping.needed,
        "enveloping_s": None if result.enveloping is None else result.enveloping.seconds,
        "contacts": result.contacts,
        "penetration_m": result.penetration_m,
        "q1": result.q1,
        "failure": failure(result),
        "wall_s": seconds,
    }
    pulls = {p.direction: p for p in result.pulls}
    for direction in DIRECTIONS:
        key = direction.replace("+", "plus_").replace("-", "minus_")
        row[f"slip_{key}_n"] = pulls[direction].slip_force_n if direction in pulls else np.nan
        row[f"onset_{key}_n"] = pulls[direction].onset_force_n if direction in pulls else np.nan
    return row


def grasp_grid(
    hands: Mapping[str, RobotHand],
    cfg: SimulateConfig,
    policies: pd.DataFrame | None,
    progress: Callable | None = None,
) -> pd.DataFrame:
    """One trial per hand, object and mode (each policy k, and enveloping only), in that order;
    ``progress(description, total)`` makes the progress bar."""
    objects = cfg.object_specs()
    if "policy" in cfg.modes and policies is None:
        raise InputError("simulate: mode policy needs map's robot_policies", hint="run the map stage with policies")
    work = []
    for name, hand in hands.items():
        for obj in objects:
            if "policy" in cfg.modes:
                work += [(name, hand, obj, "policy", k) for k in cfg.policy_k]
            if "enveloping" in cfg.modes:
                work.append((name, hand, obj, "enveloping", 0))
    rows = []
    for name, hand, obj, mode, k in progress("grasp trials", len(work))(work) if progress else work:
        preshape = hand.rest if mode == "enveloping" else policy_preshape(policies, hand, name, cfg.policy_object, k)
        rotation, origin = side_approach(hand, obj, cfg.clearance_m)
        settings = TrialSettings(
            force_scale=cfg.force_scale.get(name, 1.0),
            pull=PullSettings(rate_n_per_s=cfg.pull.rate_n_per_s, max_force_n=cfg.pull.max_force_n),
        )
        begin = time.perf_counter()
        result = run_trial(build_scene(hand, obj, rotation, origin), hand, preshape, settings)
        rows.append(trial_row(name, obj, mode, k, result, time.perf_counter() - begin))
    return pd.DataFrame(rows)
