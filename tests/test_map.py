"""Retargeting onto robot hands: tip round trips, limits, human tips, joint tables, the map functions."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from graspflow.errors import ConfigError, InputError
from graspflow.hand.joints import OPENPOSE21
from graspflow.hand.keypoints import keypoint_layout
from graspflow.hand.mjcf import to_mjcf
from graspflow.hand.model import HandGeometry, HandModel, human_tree
from graspflow.map.config import MapConfig
from graspflow.map.run import Retargeter, map_synergies, retarget_errors
from graspflow.robot.hand import load_hand
from graspflow.robot.human import HumanHand
from graspflow.robot.registry import DIGITS, hand_spec
from graspflow.robot.retarget import SolverOptions, TipSolver

MENAGERIE_HANDS = ("shadow", "allegro", "leap")


@pytest.fixture(scope="module")
def hands(menagerie_root):
    return {name: load_hand(name, menagerie_root=menagerie_root) for name in MENAGERIE_HANDS}


@pytest.mark.shared
@pytest.mark.parametrize("name", MENAGERIE_HANDS)
def test_round_trip_of_reachable_tips(hands, name):
    """Postures sampled in the limits, their tips retargeted from the mid posture: the tips come back (the
    separation of self-overlapping solutions off: many sampled postures pass through themselves)."""
    hand = hands[name]
    rng = np.random.default_rng(3)
    postures = np.tile(hand.rest, (150, 1))
    postures[:, hand.free] = rng.uniform(hand.lower[hand.free], hand.upper[hand.free], (150, len(hand.free)))
    targets = np.array([hand.tips(q) for q in postures])
    solved, errors = TipSolver(hand, options=SolverOptions(clearance=None)).solve_many(targets, hand.mid)
    assert np.median(errors) <= 1e-4
    assert np.percentile(errors, 95) <= 1e-3
    assert np.all(solved >= hand.lower - 1e-9) and np.all(solved <= hand.upper + 1e-9)


@pytest.mark.shared
def test_unreachable_targets_stay_inside_the_limits(hands):
    hand = hands["allegro"]
    far = hand.tips(hand.mid) + np.array([0.5, 0.0, 0.0])  # half a metre beyond every fingertip
    q, errors = TipSolver(hand).solve_many(far[None], hand.mid)
    assert np.all(q >= hand.lower - 1e-9) and np.all(q <= hand.upper + 1e-9)
    assert np.all(errors > 0.3)


def test_human_tips_equal_the_model_tip_keypoints():
    """The ends of the distal capsules of the exported MJCF are graspflow's tip keypoints, to 1e-9 m."""
    geometry = HandGeometry.nominal(0.19)
    model = HandModel.create(keypoint_layout(geometry), geometry)
    human = HumanHand(__import__("mujoco").MjModel.from_xml_string(to_mjcf(model)), "nominal")
    tree = human_tree()
    lower, upper = tree.bounds()
    rng = np.random.default_rng(5)
    q = np.zeros((20, len(tree)))
    q[:, 8:] = rng.uniform(lower[8:], upper[8:], (20, len(tree) - 8))  # root pose and wrist at zero
    keypoints = model.points(q)
    tips = [OPENPOSE21.index(f"{d}_4") for d in DIGITS]
    ours = human.tips(q[:, 6:], tree.joints[6:])
    np.testing.assert_allclose(ours, keypoints[:, tips], atol=1e-9)
    moved = q.copy()
    moved[:, 6:8] = [0.4, -0.2]  # the wrist moves the palm, not the tips in the palm frame
    np.testing.assert_allclose(human.tips(moved[:, 6:], tree.joints[6:]), ours, atol=1e-9)


@pytest.mark.shared
@pytest.mark.parametrize("name", MENAGERIE_HANDS)
def test_joint_table_flexes_and_spreads_like_the_human(hands, name):
    """Each finger joint of the table moves the robot's tip the way the human joint moves the human tip
    (flexion palmar, abduction radial), so that the table has no sign or order mix-up."""
    hand = hands[name]
    human = HumanHand.nominal(0.185)
    table = Retargeter(hand, MapConfig()).table
    base_angles = {j: 0.0 for j in human.joints}
    base_angles |= {f"{d}_mcp_flex": 0.5 for d in ("index", "middle", "ring", "little")}
    joints = tuple(base_angles)
    base = np.array([list(base_angles.values())])
    for digit in ("index", "middle", "ring"):
        for joint, axis in ((f"{digit}_mcp_flex", 2), (f"{digit}_pip_flex", 2), (f"{digit}_mcp_abd", 1)):
            moved = base.copy()
            moved[0, joints.index(joint)] += 0.1
            human_move = np.diff(human.tips(np.vstack([base, moved]), joints)[:, DIGITS.index(digit)], axis=0)[0]
            q, _ = table.apply(hand, np.vstack([base, moved]), joints)
            robot_tips = hand.alignment.to_human(np.array([hand.tips(p) for p in q]))
            robot_move = np.diff(robot_tips[:, hand.digits.index(digit)], axis=0)[0]
            assert np.sign(robot_move[axis]) == np.sign(human_move[axis]), (name, joint)


@pytest.mark.shared
def test_shadow_tendon_control_is_the_sum_of_j1_and_j2(hands):
    hand = hands["shadow"]
    q = hand.mid.copy()
    q[hand.joints.index("rh_FFJ1")], q[hand.joints.index("rh_FFJ2")] = 0.3, 0.5
    ctrl = dict(zip(hand.actuators, hand.ctrl(q), strict=True))
    assert ctrl["rh_A_FFJ0"] == pytest.approx(0.8, abs=1e-12)
    assert ctrl["rh_A_FFJ3"] == pytest.approx(q[hand.joints.index("rh_FFJ3")], abs=1e-12)


@pytest.mark.shared
def test_the_scale_is_the_ratio_of_middle_fingers(hands):
    for hand in hands.values():
        middle = hand.digits.index("middle")
        base = hand.model.joint(hand.spec.digits["middle"].base_joint).id
        hand.tips(hand.rest)
        length = np.linalg.norm(hand.data.site_xpos[hand.site_ids[middle]] - hand.data.xanchor[base])
        assert hand.scale == pytest.approx(length / 0.0962, rel=1e-9)
        straight = hand.alignment.to_human(hand.tips(hand.rest))[middle]
        np.testing.assert_allclose(straight[1:], 0.0, atol=1e-12)  # on the human middle finger's line
    assert 0.95 < hands["shadow"].scale < 1.2  # the Shadow hand is about human-sized


@pytest.mark.shared
def test_position_beats_the_joint_table(hands):
    """Human postures of the nominal hand: position retargeting's tips are at most half as far from the
    targets as the joint table's (median)."""
    human = HumanHand.nominal(0.185)
    rng = np.random.default_rng(2)
    tree = human_tree()
    joints = tree.joints[6:]
    lower, upper = tree.bounds()
    angles = 0.6 * rng.uniform(lower[6:], upper[6:], (30, len(joints)))
    tips = human.tips(angles, joints)
    for name in MENAGERIE_HANDS:
        retargeter = Retargeter(hands[name], MapConfig())
        errors = {}
        for method in ("joint", "position"):
            q, _ = retargeter.map(method, angles, joints, tips)
            robot = retargeter.tips_at_alignment(q)
            errors[method] = np.median(np.linalg.norm(robot - retargeter.targets(tips), axis=2))
        assert errors["position"] <= 0.5 * errors["joint"], name


def test_unknown_hand_lists_the_known_ones():
    with pytest.raises(ConfigError, match="known: allegro, allegro_left, icub, leap, rbo3, shadow, shadow_left"):
        hand_spec("robonaut")
    with pytest.raises(ValueError, match="unknown hand 'robonaut'"):
        MapConfig(hands=["robonaut"])


def test_missing_model_names_the_root(tmp_path):
    with pytest.raises(InputError, match=f"MENAGERIE_ROOT={tmp_path}"):
        load_hand("allegro", menagerie_root=tmp_path)
    with pytest.raises(InputError, match="no model file"):
        load_hand("allegro", path=tmp_path / "nope.xml")


def test_a_model_neither_under_menagerie_root_nor_cached_is_not_found(monkeypatch, tmp_path):
    """Without MENAGERIE_ROOT the mujoco-menagerie package's cache is asked; a model it has not cached and
    cannot fetch (an empty cache, a server that refuses: a machine offline) is "not found", never a failed
    download."""
    from graspflow.robot.registry import locate_model

    monkeypatch.delenv("MENAGERIE_ROOT", raising=False)
    monkeypatch.setenv("MENAGERIE_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("MENAGERIE_BASE_URL", "http://127.0.0.1:9")  # the discard port: nothing answers
    with pytest.raises(InputError) as caught:
        locate_model(hand_spec("allegro"))
    message = caught.value.message
    assert message.startswith("map: hand allegro: the model wonik_allegro/") and "is not found" in message
    assert "download" not in message.lower() and "MENAGERIE_ROOT" in caught.value.hint


@pytest.mark.shared
def test_a_table_joint_the_model_lacks_is_one_line(menagerie_root):
    spec = hand_spec("allegro").model_copy(update={"fixed_joints": ("no_such_joint",)})
    with pytest.raises(InputError, match="no joint 'no_such_joint'"):
        load_hand("allegro", menagerie_root=menagerie_root, spec=spec)


@pytest.mark.shared
def test_synergy_directions_are_linear_for_the_joint_table(hands):
    """Through the (linear) joint table a synergy maps to a straight line: residual at c/2 is zero and
    the direction is the table's gains times the component (away from the limits)."""
    human = HumanHand.nominal(0.185)
    joints = [j for j in human.joints if not j.startswith("wrist")]
    mean = {j: 0.4 if j.endswith("flex") else 0.0 for j in joints}
    component = {j: 0.05 if j.endswith("pip_flex") else 0.0 for j in joints}
    rows = [{"method": "pca", "component": 0, "coefficient_min": 0.0, "coefficient_max": 0.0, **mean}]
    rows.append({"method": "pca", "component": 1, "coefficient_min": -1.0, "coefficient_max": 1.0, **component})
    retargeter = Retargeter(hands["allegro"], MapConfig())
    out = map_synergies(pd.DataFrame(rows), {"allegro": retargeter}, ["joint"], MapConfig())
    np.testing.assert_allclose(out["residual_half_c"], 0.0, atol=1e-12)
    direction = out.set_index("joint")["direction"]
    assert direction["ffj2"] == pytest.approx(0.05) and direction["ffj1"] == pytest.approx(0.0)


def test_retarget_errors_count_kept_pinches():
    frame = pd.DataFrame(
        {
            "source": "joint_angles",
            "hand": "h",
            "method": "position",
            "tip_error_thumb_m": [0.001, 0.002, 0.003, 0.004],
            "tip_error_mean_m": 0.0,
            "human_thumb_index_m": [0.01, 0.015, 0.05, 0.06],
            "robot_thumb_index_m": [0.02, 0.04, 0.01, 0.01],
            "self_penetration_m": 0.0,
        }
    )
    row = retarget_errors(frame, {"h": 1.5}).iloc[0]
    assert row["precision_grasps"] == 2 and row["precision_kept"] == pytest.approx(0.5)  # 2 cm x 1.5 = 3 cm
    assert row["tip_error_median_m"] == pytest.approx(0.0025)


@pytest.mark.parametrize(
    ("section", "message"),
    [
        (
            "map: {hands: [robonaut]}",
            "unknown hand 'robonaut' (known: allegro, allegro_left, icub, leap, rbo3, shadow, shadow_left)",
        ),
        ("map: {methods: [telepathy]}", "map.methods"),
    ],
)
def test_grasp_map_rejects_bad_config_in_one_line(tmp_path, section, message):
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).parent / "grasp-map"
    (tmp_path / "c.yaml").write_text(f"run_dir: runs\n{section}\n")
    proc = subprocess.run([str(exe), str(tmp_path / "c.yaml")], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert "\n" not in line and "Traceback" not in line and message in line
    assert not (tmp_path / "runs").exists()


def test_map_stage_end_to_end_on_the_built_hands(small_map_run):
    from graspflow.io.artifacts import read_table

    root, _, output = small_map_run
    out = root / "run" / "map"
    postures = read_table(out / "robot_postures.parquet")
    assert set(zip(postures.hand, postures.method, strict=True)) == {
        (h, m) for h in ("icub", "rbo3") for m in ("joint", "position", "vector")
    }
    icub = load_hand("icub")
    q = postures[postures.hand == "icub"][[f"q_{j}" for j in icub.joints]].to_numpy()
    np.testing.assert_allclose(icub.coupling.enforce(q), q, atol=1e-12)  # ring and little together
    ctrl = postures[postures.hand == "icub"][[f"ctrl_{a}" for a in icub.actuators]].to_numpy()
    low, high = icub.model.actuator_ctrlrange.T
    assert np.all(ctrl >= low - 1e-12) and np.all(ctrl <= high + 1e-12)
    policies = read_table(out / "robot_policies.parquet")
    assert set(policies.k) == {1, 2, 3} and set(policies.hand) == {"icub", "rbo3"}
    assert "differs from temporal_policy by at most 0.0e+00 rad" in output
    errors = read_table(out / "retarget_errors.parquet")
    assert set(errors.hand) == {"icub", "rbo3"} and (errors.tip_error_median_m < 0.1).all()
    if "rendered figure skipped" not in output:
        assert (out / "renders" / "human_beside_robot.png").stat().st_size > 10_000
    assert (out / "figures" / "human_beside_robot.png").is_file()


def test_sequences_step_no_more_than_twice_the_human_plus_a_little(small_map_run):
    """Each retargeted grasp trial at 60 Hz: the largest joint step between frames is at most twice the
    human's largest (over the recorded joints, resampled the same way) plus 0.02 rad."""
    from graspflow.io.artifacts import read_table

    root, _, _ = small_map_run
    sequences = read_table(root / "run" / "map" / "robot_sequences.parquet")
    angles = read_table(root / "run" / "fit" / "joint_angles.parquet")
    human = [c for c in angles.columns if c.endswith(("_flex", "_abd", "_rot")) and angles[c].notna().all()]
    checked = 0
    for (_, subject, session, trial), frames in sequences.groupby(["hand", "subject", "session", "trial"]):
        frames = frames.sort_values("frame")
        recorded = angles[(angles.subject == subject) & (angles.session == session) & (angles.trial == trial)]
        recorded = recorded.sort_values("time_s")
        times = frames.time_s.to_numpy()
        human_path = np.column_stack([np.interp(times, recorded.time_s, recorded[j]) for j in human])
        robot = frames[[c for c in frames.columns if c.startswith("q_") and frames[c].notna().all()]].to_numpy()
        robot_step = np.abs(np.diff(robot, axis=0)).max()
        assert robot_step <= 2 * np.abs(np.diff(human_path, axis=0)).max() + 0.02
        checked += 1
    assert checked >= 2


def test_map_stage_is_up_to_date_and_rejects_a_run_without_grasps(small_map_run):
    from typer.testing import CliRunner

    from stages.main import app

    root, config, _ = small_map_run
    again = CliRunner().invoke(app, ["run", str(config)])
    assert again.exit_code == 0 and "map: up to date" in again.output
    before = sorted(p.name for p in (root / "run" / "map").iterdir())
    labels = read_labels(root)
    text = config.read_text() + f"  exclude_labels: [{', '.join(labels)}]\n"
    bad = root / "no_grasps.yaml"
    bad.write_text(text)
    result = CliRunner().invoke(app, ["run", str(bad)])
    assert result.exit_code == 2
    assert "no grasp postures to map" in result.output and "Traceback" not in result.output
    assert sorted(p.name for p in (root / "run" / "map").iterdir()) == before  # nothing written


def read_labels(root) -> list[str]:
    import pandas as pd

    return sorted(set(pd.read_csv(root / "data" / "mocap" / "S1_session1_trials.csv")["label"].astype(str)))


@pytest.mark.parametrize("side", ["right", "left"])
def test_keypoint_palm_frame_recovers_the_model_tips(side):
    """Keypoints of graspflow's nominal hand, moved rigidly (and mirrored for a left hand), give back
    the model's palm-frame fingertips."""
    from scipy.spatial.transform import Rotation

    from graspflow.map.keypoints import keypoint_palm_tips

    geometry = HandGeometry.nominal(0.185)
    human = HumanHand.nominal(0.185)
    rng = np.random.default_rng(4)
    lower, upper = human_tree().bounds()
    joints = human_tree().joints[8:]  # the finger and thumb joints, wrist at zero
    angles = rng.uniform(lower[8:], upper[8:], (6, len(joints))) * 0.6
    tips = human.tips(angles, joints)
    mirror = np.diag([1.0, -1.0 if side == "left" else 1.0, 1.0])
    rows = []
    for k in range(len(angles)):
        rotation, offset = Rotation.random(random_state=k).as_matrix(), rng.normal(0, 0.3, 3)
        place = lambda p: offset + rotation @ (mirror @ np.asarray(p))  # noqa: B023, E731
        row = {"side": side}
        points = {"wrist": np.zeros(3), "index_1": geometry.mcp["index"], "middle_1": geometry.mcp["middle"]}
        points |= {f"{d}_4": tips[k, i] for i, d in enumerate(DIGITS)}
        for name, point in points.items():
            row |= dict(zip((f"{name}_x", f"{name}_y", f"{name}_z"), place(point), strict=True))
        rows.append(row)
    np.testing.assert_allclose(keypoint_palm_tips(pd.DataFrame(rows)), tips, atol=1e-9)


def test_a_missing_hand_model_stops_only_the_stages_that_need_it(small_map_run, tmp_path):
    from typer.testing import CliRunner

    from stages.main import app

    root, config, _ = small_map_run
    text = config.read_text().replace("  hands: [icub, rbo3]\n", f"  hands: [shadow]\n  menagerie_root: {tmp_path}\n")
    bad = root / "no_models.yaml"
    bad.write_text(text)
    upstream = CliRunner().invoke(app, ["run", str(bad), "--until", "decompose"])
    assert upstream.exit_code == 0 and "decompose: up to date" in upstream.output
    whole = CliRunner().invoke(app, ["run", str(bad)])
    assert whole.exit_code == 2 and "MENAGERIE_ROOT" in whole.output and "Traceback" not in whole.output


@pytest.mark.parametrize("name", ["allegro", "shadow"])
def test_a_left_model_is_the_mirror_of_its_right_one(menagerie_root, name):
    """The registry's left hands: names renamed, palm frame mirrored, the joints that turn the other way
    negated. In human palm coordinates (a left hand's own mirrored frame) the left model's fingertips at the
    mirrored posture are the right model's: exactly for the Allegro; for the Shadow within 3 mm (its left
    model keeps the right distal meshes, whose pads sit off the finger's mid-plane), which is why left hands
    go onto a left model where one exists. Tips retargeted onto the left Allegro give the right one's joint
    values."""
    from graspflow.map.config import MapConfig
    from graspflow.map.run import Retargeter
    from graspflow.robot.registry import hand_spec

    right, left = (
        load_hand(name, menagerie_root=menagerie_root),
        load_hand(f"{name}_left", menagerie_root=menagerie_root),
    )
    mirror = hand_spec(name).left
    renamed = [
        next((new + j[len(old) :] for old, new in mirror.rename.items() if j.startswith(old)), j) for j in right.joints
    ]
    order = [left.joints.index(j) for j in renamed]
    sign = np.array([-1.0 if j in mirror.negate else 1.0 for j in renamed])
    assert left.spec.palm.side == "left" and np.linalg.det(left.alignment.rotation) == pytest.approx(-1.0)
    assert left.scale == pytest.approx(right.scale, rel=1e-12)
    rng = np.random.default_rng(3)
    postures = rng.uniform(right.lower, right.upper, size=(40, len(right.joints)))
    mirrored = np.zeros_like(postures)
    mirrored[:, order] = postures * sign
    gaps = np.array(
        [
            np.linalg.norm(right.alignment.to_human(right.tips(q)) - left.alignment.to_human(left.tips(m)), axis=1)
            for q, m in zip(postures, mirrored, strict=True)
        ]
    )
    if name == "allegro":
        assert gaps.max() < 1e-9
    else:
        assert 1e-4 < gaps.max() < 0.003
    if name == "allegro":
        tips = np.array([right.alignment.to_human(right.tips(q)) / right.scale for q in postures[:10]])
        on_right, _ = Retargeter(right, MapConfig()).map("position", np.zeros((10, 0)), (), tips)
        on_left, _ = Retargeter(left, MapConfig()).map("position", np.zeros((10, 0)), (), tips)
        np.testing.assert_allclose(on_left[:, order] * sign, on_right, atol=1e-6)


def test_the_compiled_small_system_solver_matches_numpy():
    """The retargeting's batched Cholesky solve against numpy's LU, stiff held diagonals included."""
    from graspflow.robot.steps import HELD_STIFFNESS, cholesky_solve

    rng = np.random.default_rng(5)
    factors = rng.normal(size=(7, 5, 4, 4))
    systems = factors @ factors.swapaxes(-1, -2) + 1e-4 * np.eye(4)
    systems[2, 1, 3, 3] += HELD_STIFFNESS
    rhs = rng.normal(size=(7, 5, 4))
    expected = np.linalg.solve(systems, rhs[..., None])[..., 0]
    solved = cholesky_solve(systems.reshape(-1, 4, 4), rhs.reshape(-1, 4)).reshape(rhs.shape)
    np.testing.assert_allclose(solved, expected, rtol=1e-9, atol=1e-12)


def test_one_compiled_digit_iteration_is_the_damped_projected_gauss_newton_step():
    """``propose``: each digit's step solves (J'J + lambda I) s = -J'r over its real coordinates that are not
    held (at a limit, pushed outward: step 0), clipped into the bounds; ``judge`` keeps a trial that lowers a
    digit's cost (damping / 3) and rejects one that raises it (damping x 4)."""
    from graspflow.robot.digit_steps import judge, propose

    rng = np.random.default_rng(8)
    batch, digits, width = 3, 2, 3
    real = np.array([[True, True, True], [True, True, False]])  # digit 1: two coordinates and a padding cell
    lower, upper = np.where(real, -1.0, 0.0), np.where(real, 1.0, 0.0)
    jac = rng.normal(size=(batch, digits, 3, width)) * real[None, :, None, :]
    residual = rng.normal(size=(batch, digits, 3))
    zb = rng.uniform(-0.5, 0.5, (batch, digits, width)) * real
    zb[0, 0, 1] = -1.0  # at its lower limit ...
    jac[0, 0, :, 1] = residual[0, 0] / np.linalg.norm(residual[0, 0])  # ... its gradient > 0: pushed outward
    damping = rng.uniform(0.01, 0.1, (batch, digits))
    done = np.zeros((batch, digits), dtype=bool)
    done[2] = True  # a posture already settled: left alone
    cost = np.full((batch, digits), 1e6)
    trial, step, moving = propose(
        jac, residual, zb, np.zeros_like(zb), 0.0, damping, done, cost, real, lower, upper, 0.0
    )
    assert moving and not done[:2].any()
    for b in range(2):
        for d in range(digits):
            J, r = jac[b, d], residual[b, d]
            held = (np.arange(width) == 1) & ((b, d) == (0, 0))
            free = real[d] & ~held
            expected = np.zeros(width)
            H = J[:, free].T @ J[:, free] + damping[b, d] * np.eye(free.sum())
            expected[free] = -np.linalg.solve(H, J[:, free].T @ r)
            np.testing.assert_allclose(step[b, d], expected, atol=1e-9)
            np.testing.assert_allclose(trial[b, d], np.clip(zb[b, d] + expected, lower[d], upper[d]), atol=1e-9)
    np.testing.assert_array_equal(step[2], 0.0)
    np.testing.assert_array_equal(trial[2], zb[2])
    # judge: tips at the targets lower digit 0's cost; tips far off raise digit 1's
    targets = rng.normal(size=(batch, digits, 3))
    trial_positions = targets.copy()
    trial_positions[:, 1] += 10.0
    weights, before = np.ones(digits), damping.copy()
    cost = np.sum(residual**2, axis=2)
    positions, new_jac = np.zeros_like(targets), jac.copy()
    judge(trial, step, trial_positions, jac * 2, targets, weights, np.zeros_like(zb), 0.0, 0.0, zb, positions, new_jac,
          residual, cost, damping, done)  # fmt: skip
    np.testing.assert_array_equal(zb[:2, 0], trial[:2, 0])
    np.testing.assert_array_equal(positions[:2, 0], targets[:2, 0])
    np.testing.assert_allclose(damping[:2, 0], before[:2, 0] / 3)
    np.testing.assert_allclose(damping[:2, 1], before[:2, 1] * 4)
    np.testing.assert_array_equal(damping[2], before[2])  # done digits untouched
    assert not done[:2].any()  # neither settled (the tolerance test at the next iteration's start ends digit 0)
    np.testing.assert_allclose(cost[:2, 0], 0.0)
    np.testing.assert_allclose(residual[:2, 0], 0.0)
