"""Grasp trials in MuJoCo: how much faster than real time a trial runs, against a bare mj_step loop."""

from __future__ import annotations

import time

import mujoco

from bench.harness import Figure, benchmark, default_config, default_run, figure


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
    simulated_steps = result.steps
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


@benchmark
def sim_grid() -> list[Figure]:
    """Seed 002's Table I grid with three jittered approaches: 5 hands x 8 objects x 4 modes x 3 samples."""
    from graspflow.io.artifacts import read_table
    from graspflow.robot.hand import load_hand
    from graspflow.sim.config import JitterOptions
    from graspflow.sim.run import grasp_grid
    from graspflow.sim.scene import build_scene, side_approach

    config = default_run("map")
    policies = read_table(config.run_dir / "map" / "robot_policies.parquet")
    cfg = config.simulate.model_copy(
        update={
            "hand_objects": {},
            "sweeps": None,
            "jitter": JitterOptions(samples=3, position_m=0.005, angle_deg=5.0),
            "render": False,  # the trials alone, against the same steps of bare mj_step
        }
    )
    hands = {name: load_hand(name, menagerie_root=config.map.menagerie_root) for name in cfg.hands}
    begin = time.perf_counter()
    grasps = grasp_grid(hands, cfg, policies, seed=config.seed)
    seconds = time.perf_counter() - begin
    # baseline: each hand and object's bare mj_step rate (controls held closed, 2,000 steps) times its steps
    bare = 0.0
    for (hand_name, object_name), trials in grasps.groupby(["hand", "object"], sort=False):
        hand, obj = hands[hand_name], cfg.object_spec(object_name)
        scene = build_scene(hand, obj, *side_approach(hand, obj, cfg.clearance_m))
        data = mujoco.MjData(scene.model)
        data.ctrl[scene.hand_actuators] = hand.ctrl(hand.mid)
        start = time.perf_counter()
        for _ in range(2000):
            mujoco.mj_step(scene.model, data)
        bare += (time.perf_counter() - start) / 2000 * int(trials["steps"].sum())
    return [
        figure(
            "sim_grid_seconds",
            seconds,
            "s",
            higher_is_better=False,
            baseline="bare mj_step loops for the same step count (each scene's rate over 2,000 steps)",
            baseline_value=bare,
            notes=(
                f"{len(grasps)} trials, {int(grasps['steps'].sum())} steps, one core; lifted "
                f"{int(grasps['lifted'].sum())}, success {int(grasps['success'].sum())}"
            ),
            bar=600.0,
        )
    ]
