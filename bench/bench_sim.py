"""Grasp trials in MuJoCo: how much faster than real time a trial runs, against a bare mj_step loop."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from bench.harness import Figure, benchmark, default_config, figure


@benchmark
def sim_trial() -> list[Figure]:
    from graspflow.robot.hand import load_hand
    from graspflow.sim.objects import CATALOGUE
    from graspflow.sim.scene import build_scene, side_approach
    from graspflow.sim.trial import TrialSettings, run_trial

    config = default_config()
    hand = load_hand("allegro", menagerie_root=config.map.menagerie_root)
    cuboid = CATALOGUE["cuboid"]
    scene = build_scene(hand, cuboid, *side_approach(hand, cuboid))
    settings = TrialSettings()
    begin = time.perf_counter()
    result = run_trial(scene, hand, hand.rest, settings)
    wall = time.perf_counter() - begin
    simulated_steps = _trial_steps(scene.model, settings, result)
    simulated = simulated_steps * scene.model.opt.timestep
    # baseline: the same number of bare mj_step calls on the same scene, the hand's controls held closed
    data = mujoco.MjData(scene.model)
    data.ctrl[scene.hand_actuators] = hand.ctrl(hand.mid)
    begin = time.perf_counter()
    for _ in range(simulated_steps):
        mujoco.mj_step(scene.model, data)
    bare = time.perf_counter() - begin
    return [
        figure(
            "sim_allegro_realtime_factor",
            simulated / wall,
            "x real time",
            higher_is_better=True,
            baseline="a bare mj_step loop over the same scene and step count",
            baseline_value=simulated / bare,
            notes=(
                f"one trial: Allegro, cuboid (mu {cuboid.friction}), enveloping from the open hand, lift, six pulls; "
                f"{simulated_steps} steps, grade {result.grade}, weakest slip {result.weakest_n:.1f} N; one core"
            ),
            bar=15.0,
        )
    ]


def _trial_steps(model, settings, result) -> int:
    """The mj_step calls of a trial: preshape, settle, enveloping, lift, hold and every pull."""
    dt = model.opt.timestep
    fixed = settings.preshape_s + settings.settle_s + settings.lift_s + settings.hold_s
    enveloping = 0.0 if result.enveloping is None else result.enveloping.seconds
    return round((fixed + enveloping) / dt) + int(np.sum([p.steps for p in result.pulls]))
