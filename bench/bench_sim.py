"""Grasp trials in MuJoCo: how much faster than real time a trial runs, against a bare mj_step loop."""

from __future__ import annotations

import time

import mujoco

from bench.harness import Figure, benchmark, default_config, default_run, figure


class _StepRecorder:
    """Wraps ``mujoco.mj_step`` while a trial runs: for every MjData it steps, the state it started from and
    the inputs (controls, mocap pose, applied forces) of each step, so that a bare loop can replay them."""

    def __init__(self):
        self.step = mujoco.mj_step
        self.segments: dict[int, tuple[mujoco.MjData, list]] = {}

    def __call__(self, model, data):
        if id(data) not in self.segments:
            start = mujoco.MjData(model)
            mujoco.mj_copyData(start, model, data)
            self.segments[id(data)] = (start, [])
        inputs = (data.ctrl.copy(), data.mocap_pos.copy(), data.mocap_quat.copy(), data.xfrc_applied.copy())
        self.segments[id(data)][1].append(inputs)
        self.step(model, data)


def _replay(model, recorder: _StepRecorder) -> float:
    """Seconds for a bare mj_step loop over the recorded segments, the inputs set before each step."""
    seconds = 0.0
    for start, steps in recorder.segments.values():
        data = mujoco.MjData(model)
        mujoco.mj_copyData(data, model, start)
        begin = time.perf_counter()
        for ctrl, mocap_pos, mocap_quat, xfrc in steps:
            data.ctrl[:], data.mocap_pos[:], data.mocap_quat[:], data.xfrc_applied[:] = (
                ctrl,
                mocap_pos,
                mocap_quat,
                xfrc,
            )
            mujoco.mj_step(model, data)
        seconds += time.perf_counter() - begin
    return seconds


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
    # baseline: the trial's own steps replayed by a bare mj_step loop (the same states, controls, mocap
    # poses and pull forces), recorded in a second run of the same trial
    recorder = _StepRecorder()
    mujoco.mj_step = recorder
    try:
        run_trial(build_scene(hand, cuboid, *side_approach(hand, cuboid)), hand, hand.rest, settings)
    finally:
        mujoco.mj_step = recorder.step
    replayed = sum(len(steps) for _, steps in recorder.segments.values())
    bare = _replay(scene.model, recorder) * simulated_steps / replayed
    return [
        figure(
            "sim_allegro_realtime_factor",
            simulated / wall,
            "x real time",
            higher_is_better=True,
            baseline="the trial's steps replayed by a bare mj_step loop (same states, controls, mocap and forces)",
            baseline_value=simulated / bare,
            notes=(
                f"one trial: Allegro, cuboid (mu {cuboid.friction}), enveloping from the open hand, lift, six pulls; "
                f"{simulated_steps} steps ({replayed} replayed), grade {result.grade}, "
                f"weakest slip {result.weakest_n:.1f} N; one core"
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
