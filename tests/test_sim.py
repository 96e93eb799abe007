"""Grasp trials in MuJoCo: contact settings, pull-out tests, grades, kinematic enveloping."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from graspflow.robot.hand import load_hand
from graspflow.sim.grade import GRADE_BANDS_N, TABLE_II_MEDIANS_N, grade
from graspflow.sim.physics import apply_settings, object_contacts
from graspflow.sim.pull import PullSettings, pull
from graspflow.sim.scene import ObjectSpec, build_scene, side_approach
from graspflow.sim.trial import TrialSettings, run_trial

CUBOID = ObjectSpec("cuboid", "box", (0.025, 0.025, 0.05), 0.1, 0.8)


def _pads(squeeze_n: float, mu: float):
    """Two pads on slide joints pressing a free box with ``squeeze_n`` each, gravity off."""
    spec = mujoco.MjSpec()
    apply_settings(spec)
    spec.option.gravity = [0.0, 0.0, 0.0]
    box = spec.worldbody.add_body(name="object")
    box.add_freejoint()
    object_contacts(box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.1), mu)
    for side in (-1, 1):
        pad = spec.worldbody.add_body(name=f"pad{side}", pos=[side * 0.03, 0.0, 0.0])
        pad.add_joint(name=f"slide{side}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0], damping=5.0)
        pad.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.03, 0.03], mass=0.2)
        push = spec.add_actuator(name=f"push{side}", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=f"slide{side}")
        push.set_to_motor()
        push.gear[0] = -side  # towards the box
    model = spec.compile()
    data = mujoco.MjData(model)
    data.ctrl[:] = squeeze_n
    for _ in range(500):
        mujoco.mj_step(model, data)
    return model, data


@pytest.mark.parametrize("squeeze_n", [5.0, 20.0])
@pytest.mark.parametrize("mu", [0.3, 1.2])
def test_a_pinch_slips_at_two_mu_n(squeeze_n, mu):
    """Coulomb: two contacts pressing with N hold up to 2 mu N (within 10 %)."""
    model, data = _pads(squeeze_n, mu)
    result = pull(model, data, model.body("object").id, "+z", None, PullSettings(max_force_n=100.0))
    assert result.slipped
    assert result.onset_force_n / (2 * mu * squeeze_n) == pytest.approx(1.0, abs=0.10)
    assert result.slip_force_n >= result.onset_force_n


def test_rolled_out_pulls_match_stepped_ones_on_the_pads():
    """mujoco.rollout's six pulls from one squeezed state against six stepped ones: the same slip force
    to one look of the ramp (0.2 N)."""
    from graspflow.sim.pull import DIRECTIONS, rolled_out_pulls

    model, data = _pads(10.0, 0.6)
    body = model.body("object").id
    stepped = []
    for direction in DIRECTIONS:
        trial = mujoco.MjData(model)
        mujoco.mj_copyData(trial, model, data)
        stepped.append(pull(model, trial, body, direction))
    rolled = rolled_out_pulls(model, data, body, list(DIRECTIONS))
    look = PullSettings().rate_n_per_s * PullSettings().check_every * model.opt.timestep
    for a, b in zip(stepped, rolled, strict=True):
        assert a.direction == b.direction and a.slipped == b.slipped
        assert abs(a.slip_force_n - b.slip_force_n) <= look + 1e-9
    assert any(p.slipped for p in rolled) and any(p.slip_force_n > 5.0 for p in rolled)


def test_more_friction_never_lowers_the_slip_force():
    forces = [pull(*_pads(10.0, mu)[:2], 1, "+z").onset_force_n for mu in (0.3, 0.6, 0.9, 1.2)]
    assert forces == sorted(forces)


def test_grade_bands_are_the_geometric_midpoints_of_table_ii():
    medians = TABLE_II_MEDIANS_N
    assert GRADE_BANDS_N == pytest.approx([math.sqrt(a * b) for a, b in itertools.pairwise(medians)])
    assert GRADE_BANDS_N == pytest.approx([8.8, 28.6, 69.0], abs=0.06)
    assert [grade(True, f) for f in medians] == [1, 2, 3, 4]
    assert grade(False, 100.0) == 0 and grade(True, 20.0, force_scale=3.0) == 1


@pytest.fixture(scope="module")
def icub():
    return load_hand("icub")


def test_without_a_hand_nothing_is_lifted(icub):
    scene = build_scene(None, CUBOID, np.eye(3), np.zeros(3))
    result = run_trial(scene, None, None, TrialSettings())
    assert not result.lifted and result.grade == 0 and result.pulls == ()


def test_an_object_welded_to_the_palm_holds_the_ramp_maximum(icub):
    rotation, origin = side_approach(icub, CUBOID, clearance_m=0.2)  # far from the object: no contact
    scene = build_scene(icub, CUBOID, rotation, origin, weld_object=True)
    result = run_trial(scene, icub, icub.rest, TrialSettings(envelope=None))
    assert result.lifted and result.rise_m == pytest.approx(0.10, abs=0.005)
    assert [p.slip_force_n for p in result.pulls] == [100.0] * 6 and not any(p.slipped for p in result.pulls)
    assert result.grade == 4


def test_the_welded_hand_holds_its_pose_under_gravity(icub):
    rotation, origin = side_approach(icub, CUBOID, clearance_m=0.2)
    scene = build_scene(icub, CUBOID, rotation, origin)
    data = mujoco.MjData(scene.model)
    data.qpos[scene.hand_qpos] = icub.mid
    data.ctrl[scene.hand_actuators] = icub.ctrl(icub.mid)
    mujoco.mj_forward(scene.model, data)
    start = data.xpos[scene.hand_base].copy()
    for _ in range(500):
        mujoco.mj_step(scene.model, data)
    assert np.linalg.norm(data.xpos[scene.hand_base] - start) < 1e-4


def test_the_allegro_envelops_and_lifts_the_cuboid(menagerie_root):
    """A side approach with the hand open, then Algorithm 1: the cuboid (0.1 kg, mu 0.8) is lifted. Six
    servos stall on it; the paper's P (ceil(6/9 x 11 flexion servos) = 8) asks for more than the 5 cm
    cuboid lets the hand's fingers touch, so enveloping runs on to the others' limits."""
    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    rotation, origin = side_approach(allegro, CUBOID)
    result = run_trial(build_scene(allegro, CUBOID, rotation, origin), allegro, allegro.rest, TrialSettings())
    assert result.enveloping.needed == 8 and result.enveloping.stationary >= 6
    assert result.enveloping.ended_by == "limits" and not result.enveloping.success
    assert result.lifted and result.grade >= 2 and result.contacts >= 3
    assert 5.0 < result.weakest_n < 100.0 and result.q1 > 0
    settings, dt = TrialSettings(), 0.002
    phases = settings.preshape_s + settings.approach_s + settings.settle_s + settings.lift_s + settings.hold_s
    expected = round(phases / dt) + round(result.enveloping.seconds / dt) + sum(p.steps for p in result.pulls)
    assert abs(result.steps - expected) <= 1  # every mj_step of the trial is counted


def test_fingers_that_close_on_nothing_are_not_an_envelope(menagerie_root):
    """20 cm from the cuboid the Allegro's fingers close to their limits and stop there: no finger touches
    the object, so none counts as stationary and enveloping does not report success."""
    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    rotation, origin = side_approach(allegro, CUBOID, clearance_m=0.2)
    result = run_trial(build_scene(allegro, CUBOID, rotation, origin), allegro, allegro.rest, TrialSettings())
    assert not result.enveloping.success and result.enveloping.stationary == 0
    assert result.enveloping.ended_by == "limits" and not result.lifted and result.contacts == 0


def test_the_left_allegro_is_placed_and_lifts_the_cuboid_too(menagerie_root):
    """A left model's palm frame is mirrored: the hand base still gets a proper rotation, with the palm's
    distal and dorsal axes where the approach wants them, and the left hand lifts the cuboid."""
    from graspflow.sim.scene import hand_base_pose

    left = load_hand("allegro_left", menagerie_root=menagerie_root)
    rotation, origin = side_approach(left, CUBOID)
    _, base = hand_base_pose(left, rotation, origin)
    assert np.linalg.det(base) == pytest.approx(1.0) and np.allclose(base @ base.T, np.eye(3))
    placed = base @ left.alignment.rotation  # the hand's palm axes in the world
    np.testing.assert_allclose(placed[:, [0, 2]], rotation[:, [0, 2]], atol=1e-12)
    result = run_trial(build_scene(left, CUBOID, rotation, origin), left, left.rest, TrialSettings())
    assert result.lifted and result.grade >= 1 and result.contacts >= 3


def test_the_open_hand_starts_clear_of_the_table_and_the_object(menagerie_root):
    """mj_geomDistance at the start. Thumb up, the open Allegro's lowest finger reaches 1.8 cm into the
    table: it is raised by that and clears everything. Forced thumb down, its thumb reaches deeper (the hand
    is raised more) and under the object, so that start is left in collision. Placed 3.5 cm closer, it
    overlaps the cuboid and backs off until it clears it."""
    from graspflow.sim.scene import deepest_overlap
    from graspflow.sim.trial import _clear_start, _place_hand, _turned

    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    starts = {}
    for name, clearance, turns in (("up", 0.015, (0.0, 180.0)), ("down", 0.015, (180.0,)), ("in", -0.02, (0.0,))):
        scene = build_scene(allegro, CUBOID, *side_approach(allegro, CUBOID, clearance_m=clearance))
        data = mujoco.MjData(scene.model)
        data.qpos[scene.hand_qpos] = allegro.rest
        _place_hand(scene, data, *_turned(scene, turns[0]))
        before = deepest_overlap(scene, data, scene.obstacles[1]), deepest_overlap(scene, data, scene.obstacles[0])
        settings = TrialSettings(approach_turns_deg=turns)
        *_, turn, raised, backoff, overlap = _clear_start(scene, data, settings)
        assert deepest_overlap(scene, data) == pytest.approx(overlap, abs=1e-9)  # data is left at the start
        starts[name] = (before, turn, raised, backoff, overlap)
    (in_table, _), turn, raised, backoff, overlap = starts["up"]
    assert turn == 0.0 and in_table > 0.01 and raised == pytest.approx(in_table + 0.001, abs=1e-6)
    assert backoff == 0.0 and overlap <= 0.001
    assert starts["down"][2] > raised + 0.005 and starts["down"][4] > 0.001  # left in collision
    (_, in_object), _, _, backoff, overlap = starts["in"]
    assert in_object > 0.005 and backoff >= in_object - 0.005 and overlap <= 0.001


def test_q1_of_the_unit_wrenches_is_one_over_root_six():
    from graspflow.sim.quality import hull_margin

    assert hull_margin(np.vstack([np.eye(6), -np.eye(6)])) == pytest.approx(1 / math.sqrt(6), abs=1e-12)


def _origin_strictly_inside(wrenches: np.ndarray) -> bool:
    """linprog: the largest t with sum(l) = 1, l >= t and sum(l_i w_i) = 0 is positive only when the
    origin is a strictly positive combination of all the wrenches (inside the hull, full-dimensional)."""
    from scipy.optimize import linprog

    n = len(wrenches)
    cost = np.r_[np.zeros(n), -1.0]
    equality = np.vstack([np.c_[wrenches.T, np.zeros(6)], np.r_[np.ones(n), 0.0]])
    upper = np.c_[-np.eye(n), np.ones(n)]
    result = linprog(
        cost,
        A_ub=upper,
        b_ub=np.zeros(n),
        A_eq=equality,
        b_eq=np.r_[np.zeros(6), 1.0],
        bounds=[(0, None)] * n + [(None, None)],
    )
    # a positive combination that also spans the space: rank 6
    return result.status == 0 and -result.fun > 1e-9 and np.linalg.matrix_rank(wrenches, tol=1e-9) == 6


def test_q1_is_positive_exactly_when_the_origin_is_inside_the_wrench_hull():
    from graspflow.sim.quality import contact_wrenches, q1

    rng = np.random.default_rng(5)
    agree = {True: 0, False: 0}
    for _ in range(60):
        n = int(rng.integers(2, 6))
        directions = rng.normal(size=(n, 3))
        points = directions / np.linalg.norm(directions, axis=1, keepdims=True) * 0.03
        normals = -points / 0.03 + rng.normal(0, 0.6, (n, 3))  # roughly inward, some far off
        mu = float(rng.uniform(0.2, 1.0))
        quality = q1(points, normals, mu, np.zeros(3))
        inside = _origin_strictly_inside(contact_wrenches(points, normals, mu, np.zeros(3)))
        assert (quality > 1e-9) == inside
        agree[inside] += 1
    assert agree[True] >= 5 and agree[False] >= 5  # both cases were met


def test_q1_is_unchanged_when_object_and_contacts_move_rigidly():
    from scipy.spatial.transform import Rotation

    from graspflow.sim.quality import q1

    points = np.vstack([np.eye(3), -np.eye(3)]) * 0.03  # the face centres of a cube
    normals = -points / np.linalg.norm(points, axis=1, keepdims=True)
    before = q1(points, normals, 0.6, np.zeros(3))
    rotation, shift = Rotation.random(random_state=2).as_matrix(), np.array([0.3, -0.1, 0.5])
    after = q1(points @ rotation.T + shift, normals @ rotation.T, 0.6, shift, frame=rotation)
    assert before > 0 and after == pytest.approx(before, rel=1e-9)


def _simulate_config(small_map_run, section: str, name: str):
    root, config, _ = small_map_run
    path = root / name
    path.write_text(config.read_text() + section)
    return root, path


def test_simulate_stage_grades_every_hand_object_and_mode(small_map_run):
    from typer.testing import CliRunner

    from graspflow.io.artifacts import read_table
    from stages.main import app

    root = small_map_run[0]
    label = read_table(root / "run" / "map" / "robot_postures.parquet")["label"].iloc[0]  # a recorded grasp type
    section = (
        "simulate:\n  hands: [icub, rbo3]\n  objects: [cuboid, cylinder]\n  policy_k: [2]\n"
        "  hand_objects: {rbo3: [lemon]}\n  modes: [policy, enveloping, posture]\n"
        f"  grasp_types: {{cuboid: {label}, cylinder: {label}, lemon: {label}}}\n"
        "  approach: {cylinder: {direction: top}}\n"
    )
    root, config = _simulate_config(small_map_run, section, "simulate.yaml")
    result = CliRunner().invoke(app, ["run", str(config)])
    assert result.exit_code == 0, result.output
    grasps = read_table(root / "run" / "simulate" / "grasps.parquet")
    assert len(grasps) == 2 * 2 * 3 + 3  # the lemon for the RBO Hand 3 alone
    assert set(grasps[grasps.object == "lemon"].hand) == {"rbo3"}
    modes = {("policy", 2), ("enveloping", 0), ("posture", 0)}
    assert set(zip(grasps["mode"], grasps["k"], strict=True)) == modes
    assert (grasps.grasp_type == np.where(grasps["mode"] == "posture", label, "")).all()
    assert grasps.grade.between(0, 4).all() and (grasps.grade[~grasps.lifted] == 0).all()
    lifted = grasps[grasps.lifted]
    assert (lifted.weakest_slip_n > 0).all() and (
        lifted[[c for c in grasps if c.startswith("slip_")]].notna()
    ).all().all()
    assert grasps.enveloping_success.notna().all()  # the iCub's flexion motors envelop, and the RBO's pressures
    assert (root / "run" / "simulate" / "figures" / "table_i.png").is_file()
    if "snapshots skipped" not in result.output:  # a snapshot per hand and object, the lemon's too
        from PIL import Image

        with Image.open(root / "run" / "simulate" / "renders" / "snapshots.png") as sheet:
            assert sheet.size[0] > 400 and sheet.size[1] > 200
        assert "drew 5 snapshots" in result.output
    again = CliRunner().invoke(app, ["run", str(config)])
    assert "simulate: up to date" in again.output


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("simulate:\n  hands: [icub]\n  objects: [anvil]\n", "unknown object 'anvil'"),
        ("simulate:\n  hands: [icub]\n  friction: 3.0\n", "friction 3.0 is outside (0, 2]"),
        ("simulate:\n  hands: [icub]\n  hand_objects: {rbo3: [lemon]}\n", "'rbo3' is not one of simulate.hands"),
        ("simulate:\n  hands: [icub]\n  hand_objects: {icub: [anvil]}\n", "unknown object 'anvil'"),
        ("simulate:\n  hands: [icub]\n  sweeps: {objects: [anvil]}\n", "unknown object 'anvil'"),
        ("simulate:\n  hands: [icub]\n  sweeps: {friction: [0.5, 2.5]}\n", "friction 2.5 is outside (0, 2]"),
        ("simulate:\n  hands: [icub]\n  sweeps: {hands: [leap]}\n", "'leap' is not one of simulate.hands"),
        ("simulate:\n  hands: [icub]\n  approach: {anvil: {direction: top}}\n", "'anvil' is not an object of the run"),
        (
            "simulate:\n  hands: [icub]\n  objects: [cuboid]\n  modes: [posture]\n  grasp_types: {cylinder: tripod}\n",
            "need simulate.grasp_types for 'cuboid'",
        ),
        (
            "simulate:\n  hands: [icub]\n  objects: [cuboid]\n  modes: [posture]\n  grasp_types: {cuboid: tip_pinch}\n",
            "no position posture of a 'tip_pinch' trial for icub",
        ),
        ("simulate:\n  hands: [icub]\n  objects: [cuboid]\n  modes: [grasp_type]\n", "robot_grasp_types"),
        (
            "simulate:\n  hands: [icub, rbo3]\n  objects: [cuboid]\n  synergy_grasps: {hands: [rbo3]}\n",
            "the synergy grasps need map's robot_synergy_grasps, which map builds from a PCA of the ContactPose "
            "keypoint angles (decompose's keypoint_synergies)",
        ),
        ("simulate:\n  hands: [icub]\n  synergy_grasps: {hands: [rbo3]}\n", "'rbo3' is not one of simulate.hands"),
        ("simulate:\n  hands: [icub]\n  synergy_grasps: {objects: [anvil]}\n", "unknown object 'anvil'"),
        ("simulate:\n  hands: [icub]\n  synergy_grasps: {methods: {rbo4: joint}}\n", "'rbo4' is not a known hand"),
        (
            "simulate:\n  hands: [icub]\n  objects: [brick]\n"
            "  custom: {brick: {shape: box, size: [0.02, 0.02, -0.01], mass: 0.1}}\n",
            "sizes and mass must be positive",
        ),
    ],
)
def test_simulate_rejects_bad_objects_in_one_line(small_map_run, section, message):
    from typer.testing import CliRunner

    from stages.main import app

    root, config = _simulate_config(small_map_run, section, "bad_simulate.yaml")
    before = sorted(p.name for p in root.joinpath("run").iterdir())
    result = CliRunner().invoke(app, ["run", str(config)])
    assert result.exit_code == 2 and message in result.output and "Traceback" not in result.output
    assert sorted(p.name for p in root.joinpath("run").iterdir()) == before


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    [(0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0), (5, 10, 0.2366, 0.7634), (1, 10, 0.0179, 0.4042)],
)
def test_wilson_intervals_match_the_published_values(successes, trials, low, high):
    from graspflow.sim.sweeps import wilson_interval

    assert wilson_interval(successes, trials) == pytest.approx((low, high), abs=1e-4)


def test_jitter_is_seeded_bounded_and_turns_about_the_object_axis(icub):
    from graspflow.sim.sweeps import jitter_approach, jitter_rng

    rotation, origin = side_approach(icub, CUBOID)
    centre = np.array([0.0, 0.0, CUBOID.half_height()])
    poses = []
    for sample in range(20):
        rng = jitter_rng(7, "icub", "cuboid", sample=sample)
        turned, moved, shift, turn = jitter_approach(rotation, origin, CUBOID, rng, 0.0, 10.0)
        np.testing.assert_allclose(turned @ turned.T, np.eye(3), atol=1e-12)
        assert abs(turn) <= np.deg2rad(10.0) and np.all(shift == 0)
        # a turn about the vertical axis keeps the palm's height and its distance from the axis
        assert moved[2] == pytest.approx(origin[2])
        assert np.linalg.norm((moved - centre)[:2]) == pytest.approx(np.linalg.norm((origin - centre)[:2]))
        _, shifted, shift, _ = jitter_approach(
            rotation, origin, CUBOID, jitter_rng(7, "icub", "cuboid", sample=sample), 0.005, 0.0
        )
        assert np.linalg.norm(shift) <= 0.005 and np.allclose(shifted - origin, shift)
        poses.append(moved)
    again = jitter_approach(rotation, origin, CUBOID, jitter_rng(7, "icub", "cuboid", sample=3), 0.0, 10.0)[1]
    np.testing.assert_array_equal(again, poses[3])
    assert len({tuple(p) for p in poses}) == 20


def _sweep_config(**options):
    from graspflow.config.executors import JoblibExecutor
    from graspflow.sim.config import JitterOptions, SimulateConfig, SweepOptions

    sweep = SweepOptions(mode="enveloping", jitter=JitterOptions(), **options)
    in_process = JoblibExecutor(workers=1)  # the hands are loaded here, not by name in workers
    return SimulateConfig(
        hands=["allegro"], objects=["cuboid"], modes=["enveloping"], sweeps=sweep, executor=in_process
    )


def test_the_same_grasp_holds_more_with_friction_and_never_more_with_mass(menagerie_root):
    """One real grasp (Allegro, enveloping, the cuboid at its own mu 0.8 and 0.1 kg), pulled with the
    object's friction at 0.3 to 1.2 and its mass at 0.05 to 0.2 kg: the weakest direction's slip force
    never falls as the friction rises, and a heavier object is never held more than 5 % better (the
    same tolerance as for the force range: a mass set at the lifted state lets the object settle anew in
    the grip; measured 22.0, 22.6, 22.2 N)."""
    from graspflow.sim.run import grasp_grid
    from graspflow.sim.sweeps import sweep_table

    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    cfg = _sweep_config(friction=[0.3, 0.6, 0.9, 1.2], mass_kg=[0.05, 0.1, 0.2], during="pulls")
    grasps = grasp_grid({"allegro": allegro}, cfg, {})
    by_friction = grasps[grasps.sweep == "friction"].sort_values("mu")
    by_mass = grasps[grasps.sweep == "mass_kg"].sort_values("mass_kg")
    assert list(by_friction.mu) == [0.3, 0.6, 0.9, 1.2] and list(by_mass.mass_kg) == [0.05, 0.1, 0.2]
    slip = by_friction.weakest_slip_n.to_numpy()
    assert np.all(np.diff(slip) >= 0) and slip[-1] > slip[0], slip
    by_mass_n = by_mass.weakest_slip_n.to_numpy()
    assert np.all(by_mass_n[1:] <= 1.05 * np.minimum.accumulate(by_mass_n)[:-1]), by_mass_n.tolist()
    assert by_mass_n[-1] <= by_mass_n[0] * 1.05
    sweeps = sweep_table(grasps)
    assert len(sweeps) == 7 and (sweeps.trials == 1).all()
    held = sweeps.set_index(["sweep", "value"]).success_rate
    assert held[("friction", 1.2)] >= held[("friction", 0.3)]


def test_a_lifted_grasp_pulled_by_rollout_grades_as_when_stepped(menagerie_root):
    """The Allegro's cuboid grasp, its pulls stepped and rolled out (the hand's mocap target among the
    rollout's controls, else the welded hand would snap back): every direction within one look (0.2 N),
    the same grade."""
    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    rotation, origin = side_approach(allegro, CUBOID)
    results = [
        run_trial(build_scene(allegro, CUBOID, rotation, origin), allegro, allegro.rest, TrialSettings(rollout_pulls=r))
        for r in (False, True)
    ]
    stepped, rolled = (r.pulls for r in results)
    assert len(stepped) == len(rolled) == 6
    for a, b in zip(stepped, rolled, strict=True):
        assert abs(a.slip_force_n - b.slip_force_n) <= 0.2 + 1e-9, (a, b)
    assert results[0].grade == results[1].grade and results[0].lifted


def test_a_larger_forcerange_never_weakens_the_same_grasp(menagerie_root):
    """The Allegro's cuboid grasp with every servo limited to 0.2 N m, which the squeeze saturates; its
    pulls with the limits raised 1.5, 2 and 4 times: the weakest slip force never falls by more than 5 %
    (measured 8.4, 11.0, 13.6, 14.8 N), and it rises once the limit is doubled."""
    allegro = load_hand("allegro", menagerie_root=menagerie_root)
    rotation, origin = side_approach(allegro, CUBOID)
    weakest = []
    for scale in (1.0, 1.5, 2.0, 4.0):
        scene = build_scene(allegro, CUBOID, rotation, origin)
        scene.model.actuator_forcelimited[scene.hand_actuators] = 1
        scene.model.actuator_forcerange[scene.hand_actuators] = [-0.2, 0.2]
        result = run_trial(scene, allegro, allegro.rest, TrialSettings(pull_forcerange_scale=scale))
        assert result.lifted
        weakest.append(result.weakest_n)
    assert all(b >= 0.95 * a for a, b in itertools.pairwise(weakest)), weakest
    assert weakest[2] > 1.1 * weakest[0], weakest


def test_the_same_seed_gives_the_same_grasps_and_dask_gives_joblib_s(icub):
    from distributed import LocalCluster

    from graspflow.config.executors import DaskExecutor, JoblibExecutor
    from graspflow.sim.config import JitterOptions, SimulateConfig
    from graspflow.sim.run import HandSource, grasp_grid

    jitter = JitterOptions(samples=2, position_m=0.004, angle_deg=6.0)
    in_process = JoblibExecutor(workers=1)
    cfg = SimulateConfig(hands=["icub"], objects=["cylinder"], modes=["enveloping"], jitter=jitter, executor=in_process)
    first = grasp_grid({"icub": icub}, cfg, {}, seed=4).drop(columns="wall_s")
    again = grasp_grid({"icub": icub}, cfg, {}, seed=4).drop(columns="wall_s")
    other = grasp_grid({"icub": icub}, cfg, {}, seed=5).drop(columns="wall_s")
    assert first.equals(again) and len(first) == 2
    assert not np.allclose(first.jitter_turn_deg, other.jitter_turn_deg)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        spread = cfg.model_copy(update={"executor": DaskExecutor(kind="dask", address=cluster.scheduler_address)})
        sources = {"icub": HandSource("icub", None, None)}
        on_dask = grasp_grid({"icub": icub}, spread, {}, seed=4, sources=sources).drop(columns="wall_s")
    assert on_dask.equals(first)
